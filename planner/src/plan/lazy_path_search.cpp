#include "maam/plan/lazy_path_search.hpp"

#include <algorithm>
#include <limits>

namespace maam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
enum : signed char { kUnknown = -1, kFails = 0, kPasses = 1 };

class Search {
 public:
  Search(std::span<const CandidateColumn> columns, const std::array<double, 2>& start,
         const std::array<bool, 2>& continuous, const NodeFilter& node_ok, const EdgeFilter& edge_ok,
         const ForEach& for_each, std::size_t batch)
      : columns_(columns), start_(start), continuous_(continuous), node_ok_(node_ok), edge_ok_(edge_ok),
        for_each_(for_each), batch_(std::max<std::size_t>(1, batch)) {
    const std::size_t m = columns.size();
    node_offset_.assign(m + 1, 0);
    edge_offset_.assign(m + 1, 0);
    for (std::size_t c = 0; c < m; ++c) {
      node_offset_[c + 1] = node_offset_[c] + columns[c].size();
      edge_offset_[c + 1] = edge_offset_[c] + (c > 0 ? columns[c - 1].size() * columns[c].size() : 0);
    }
    node_.assign(node_offset_.back(), node_ok ? kUnknown : kPasses);
    edge_.assign(edge_offset_.back(), edge_ok ? kUnknown : kPasses);
    // The weights, once: each failure found relaxes the columns after it again.
    weight_.resize(edge_offset_.back());
    for (std::size_t c = 1; c < m; ++c)
      for (std::size_t a = 0; a < columns[c - 1].size(); ++a)
        for (std::size_t b = 0; b < columns[c].size(); ++b)
          weight_[edge_index(c, int(a), int(b))] =
              rotary_distance(columns[c - 1][a].rotary_rad, columns[c][b].rotary_rad, continuous);
    cost_.assign(node_offset_.back(), kInf);
    back_.assign(node_offset_.back(), -1);
  }

  LazyPathResult run() {
    LazyPathResult r;
    if (columns_.empty() || std::any_of(columns_.begin(), columns_.end(), [](const auto& c) { return c.empty(); }))
      return r;
    bool use_edges = true;
    std::size_t from = 0;
    std::vector<int> path;
    for (;;) {
      relax(from, use_edges);
      if (!trace(path)) {
        if (use_edges) {  // the free nodes alone may still join up: fall back to them
          use_edges = false, from = 0;
          continue;
        }
        r.no_free_node = first_column_without_free_node();
        r.nodes_checked = nodes_checked_, r.edges_checked = edges_checked_;
        return r;
      }
      if (const auto failed = check_nodes(path)) {
        from = *failed;
        continue;
      }
      if (!use_edges) break;
      if (const auto failed = check_edges(path)) {
        from = *failed;
        continue;
      }
      break;
    }
    if (!use_edges) {
      r.edges_blocked = true;
      while (check_edges(path)) {
      }
      for (std::size_t c = 1; c < path.size(); ++c)
        if (edge_[edge_index(c, path[c - 1], path[c])] == kFails) r.failing_edges.push_back(c);
    }
    r.picks = std::move(path);
    r.nodes_checked = nodes_checked_, r.edges_checked = edges_checked_;
    return r;
  }

 private:
  std::size_t node_index(std::size_t c, int j) const { return node_offset_[c] + std::size_t(j); }
  std::size_t edge_index(std::size_t c, int a, int b) const {
    return edge_offset_[c] + std::size_t(a) * columns_[c].size() + std::size_t(b);
  }

  //! The dynamic program from column `c0` on (the columns before keep their costs): each node's
  //! cheapest predecessor over what is not known to fail, lower index on ties.
  void relax(std::size_t c0, bool use_edges) {
    for (std::size_t c = c0; c < columns_.size(); ++c) {
      const CandidateColumn& to = columns_[c];
      for (std::size_t b = 0; b < to.size(); ++b) {
        const std::size_t ib = node_index(c, int(b));
        cost_[ib] = kInf, back_[ib] = -1;
        if (node_[ib] == kFails) continue;
        if (c == 0) {
          cost_[ib] = rotary_distance(start_, to[b].rotary_rad, continuous_);
          continue;
        }
        const std::size_t from = columns_[c - 1].size();
        for (std::size_t a = 0; a < from; ++a) {
          const double before = cost_[node_index(c - 1, int(a))];
          const std::size_t e = edge_index(c, int(a), int(b));
          if (before == kInf || (use_edges && edge_[e] == kFails)) continue;
          const double total = before + weight_[e];
          if (total < cost_[ib]) cost_[ib] = total, back_[ib] = int(a);
        }
      }
    }
  }

  bool trace(std::vector<int>& path) const {
    const std::size_t last = columns_.size() - 1;
    int best = -1;
    for (std::size_t j = 0; j < columns_[last].size(); ++j) {
      const double c = cost_[node_index(last, int(j))];
      if (c < kInf && (best < 0 || c < cost_[node_index(last, best)])) best = int(j);
    }
    if (best < 0) return false;
    path.assign(columns_.size(), -1);
    path[last] = best;
    for (std::size_t c = last; c > 0; --c) path[c - 1] = back_[node_index(c, path[c])];
    return true;
  }

  //! Checks the path's unknown nodes, a batch at a time; the first column where one fails.
  std::optional<std::size_t> check_nodes(const std::vector<int>& path) {
    std::vector<std::size_t> cols;
    for (std::size_t c = 0; c < path.size();) {
      cols.clear();
      for (; c < path.size() && cols.size() < batch_; ++c)
        if (node_[node_index(c, path[c])] == kUnknown) cols.push_back(c);
      if (cols.empty()) break;
      run_batch(cols.size(), [&](std::size_t k) {
        const std::size_t col = cols[k];
        node_[node_index(col, path[col])] = node_ok_(col, std::size_t(path[col])) ? kPasses : kFails;
      });
      nodes_checked_ += cols.size();
      for (const std::size_t col : cols)
        if (node_[node_index(col, path[col])] == kFails) return col;
    }
    return std::nullopt;
  }

  std::optional<std::size_t> check_edges(const std::vector<int>& path) {
    std::vector<std::size_t> cols;
    for (std::size_t c = 1; c < path.size();) {
      cols.clear();
      for (; c < path.size() && cols.size() < batch_; ++c)
        if (edge_[edge_index(c, path[c - 1], path[c])] == kUnknown) cols.push_back(c);
      if (cols.empty()) break;
      run_batch(cols.size(), [&](std::size_t k) {
        const std::size_t col = cols[k];
        const bool ok = edge_ok_(col - 1, std::size_t(path[col - 1]), std::size_t(path[col]));
        edge_[edge_index(col, path[col - 1], path[col])] = ok ? kPasses : kFails;
      });
      edges_checked_ += cols.size();
      for (const std::size_t col : cols)
        if (edge_[edge_index(col, path[col - 1], path[col])] == kFails) return col;
    }
    return std::nullopt;
  }

  void run_batch(std::size_t count, const std::function<void(std::size_t)>& body) const {
    if (for_each_ && count > 1) {
      for_each_(count, body);
    } else {
      for (std::size_t k = 0; k < count; ++k) body(k);
    }
  }

  //! The first column every node of which fails. A column before it with no node known to pass
  //! has its unknown ones checked, so the column reported is the first, as with every node checked.
  std::size_t first_column_without_free_node() {
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      bool passes = false;
      for (std::size_t j = 0; j < columns_[c].size() && !passes; ++j) {
        signed char& s = node_[node_index(c, int(j))];
        if (s == kUnknown) s = node_ok_(c, j) ? kPasses : kFails, ++nodes_checked_;
        passes = s == kPasses;
      }
      if (!passes) return c;
    }
    return columns_.size();  // not reached: the search found no path over the free nodes
  }

  std::span<const CandidateColumn> columns_;
  const std::array<double, 2>& start_;
  const std::array<bool, 2>& continuous_;
  const NodeFilter& node_ok_;
  const EdgeFilter& edge_ok_;
  const ForEach& for_each_;
  std::size_t batch_;
  std::vector<std::size_t> node_offset_, edge_offset_;
  std::vector<signed char> node_, edge_;
  std::vector<double> weight_;  //!< per edge, as edge_
  std::vector<double> cost_;
  std::vector<int> back_;
  std::size_t nodes_checked_ = 0, edges_checked_ = 0;
};

}  // namespace

LazyPathResult lazy_shortest_path(std::span<const CandidateColumn> columns, const std::array<double, 2>& start_rotary_rad,
                                  const std::array<bool, 2>& continuous, const NodeFilter& node_ok,
                                  const EdgeFilter& edge_ok, const ForEach& for_each, std::size_t batch) {
  return Search(columns, start_rotary_rad, continuous, node_ok, edge_ok, for_each, batch).run();
}

}  // namespace maam
