// The candidate graph's shortest path when nodes and edges have costly validity checks (a pose and
// a swept-head collision test): the path is found first, then only its own nodes and edges are
// checked, and the path is searched again past the first that fails (LazyPRM's idea on a layered
// graph). The result costs what filtering every node and edge first would give.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "maam/plan/candidate_graph.hpp"

namespace maam {

//! False removes column `column`'s node `node`.
using NodeFilter = std::function<bool(std::size_t column, std::size_t node)>;
//! Runs body(0), ..., body(count - 1), in any order or at once; the filters must then be safe to
//! call from several threads. Empty: one after the other.
using ForEach = std::function<void(std::size_t count, const std::function<void(std::size_t)>& body)>;

struct LazyPathResult {
  std::vector<int> picks;                    //!< node per column; empty when `no_free_node`
  std::optional<std::size_t> no_free_node;   //!< the first column whose every node fails the node filter
  //! No chain of free edges joins the free nodes: `picks` is the shortest path over the free nodes
  //! alone and these are the columns k whose edge from column k - 1 fails.
  std::vector<std::size_t> failing_edges;
  bool edges_blocked = false;
  std::size_t nodes_checked = 0, edges_checked = 0;
};

//! The shortest path (shortest_path's costs and ties) over the nodes `node_ok` and the edges
//! `edge_ok` pass. Each filter is asked at most once per node or edge, and only about those on a
//! path that is shortest among the ones not yet ruled out. Unchecked items of the current path are
//! checked `batch` at a time through `for_each` (in column order, nodes before edges), so which
//! are checked does not depend on how for_each runs them.
LazyPathResult lazy_shortest_path(std::span<const CandidateColumn> columns, const std::array<double, 2>& start_rotary_rad,
                                  const std::array<bool, 2>& continuous, const NodeFilter& node_ok,
                                  const EdgeFilter& edge_ok, const ForEach& for_each = {}, std::size_t batch = 16);

}  // namespace maam
