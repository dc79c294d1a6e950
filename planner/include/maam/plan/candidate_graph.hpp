// The candidate graph (ALGORITHM.md step 4): one column of machine configurations per waypoint,
// edges between neighbouring columns weighted by the L1 rotary change, solved as a shortest path by
// a dynamic program over the columns (the graph is a layered DAG, so this equals Dijkstra).
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "maam/machine/kinematics.hpp"

namespace maam {

struct CandidateNode {
  std::array<double, 2> rotary_rad{};     //!< principal values for continuous axes, absolute otherwise
  Vec3 linear_mm = Vec3::Zero();          //!< linear axes that put the tip on the waypoint [mm]
  int variant = 0;                        //!< which candidate orientation of the waypoint it solves
};

using CandidateColumn = std::vector<CandidateNode>;

//! Edge weight |d0| + |d1|; a continuous axis takes the winding-aware (shortest) difference.
double rotary_distance(const std::array<double, 2>& a, const std::array<double, 2>& b,
                       const std::array<bool, 2>& continuous);

//! Edge filter (e.g. a swept-volume collision check): false removes the edge from node `from` of
//! column `column` to node `to` of the column after it. Indices, as for nodes: a caller that
//! searches a changed graph again can keep what it learnt about the edges it kept.
using EdgeFilter = std::function<bool(std::size_t column, std::size_t from, std::size_t to)>;

//! Index of the chosen node per column; empty when some column is empty. The first column's
//! nodes cost their distance from `start_rotary_rad`. Ties go to the lower node index, so the
//! result is deterministic. O(sum |N_i||N_i+1|) time, O(sum |N_i|) memory. With validity checks,
//! lazy_shortest_path (lazy_path_search.hpp).
std::vector<int> shortest_path(std::span<const CandidateColumn> columns,
                               const std::array<double, 2>& start_rotary_rad,
                               const std::array<bool, 2>& continuous);

}  // namespace maam
