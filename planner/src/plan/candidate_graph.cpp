#include "maam/plan/candidate_graph.hpp"

#include <algorithm>
#include <limits>
#include <utility>

namespace maam {

double rotary_distance(const std::array<double, 2>& a, const std::array<double, 2>& b,
                       const std::array<bool, 2>& continuous) {
  double d = 0.0;
  for (int i = 0; i < 2; ++i) {
    const double delta = b[i] - a[i];
    d += std::abs(continuous[i] ? wrap_angle(delta) : delta);
  }
  return d;
}

std::vector<int> shortest_path(std::span<const CandidateColumn> columns,
                               const std::array<double, 2>& start_rotary_rad,
                               const std::array<bool, 2>& continuous) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (columns.empty()) return {};
  for (const auto& column : columns)
    if (column.empty()) return {};

  // Back-pointers in one flat array: column i's nodes start at offset[i].
  std::vector<std::size_t> offset(columns.size() + 1, 0);
  for (std::size_t i = 0; i < columns.size(); ++i) offset[i + 1] = offset[i] + columns[i].size();
  std::vector<int> back(offset.back(), -1);
  std::vector<double> cost(columns[0].size());
  for (std::size_t j = 0; j < columns[0].size(); ++j)
    cost[j] = rotary_distance(start_rotary_rad, columns[0][j].rotary_rad, continuous);

  std::vector<double> next;
  for (std::size_t i = 1; i < columns.size(); ++i) {
    const CandidateColumn& from = columns[i - 1];
    const CandidateColumn& to = columns[i];
    next.assign(to.size(), kInf);
    int* back_i = back.data() + offset[i];
    for (std::size_t b = 0; b < to.size(); ++b)
      for (std::size_t a = 0; a < from.size(); ++a) {
        const double c = cost[a] + rotary_distance(from[a].rotary_rad, to[b].rotary_rad, continuous);
        if (c < next[b]) {  // strict: the lower predecessor index wins ties
          next[b] = c;
          back_i[b] = int(a);
        }
      }
    cost.swap(next);
  }

  int best = 0;
  for (std::size_t j = 1; j < cost.size(); ++j)
    if (cost[j] < cost[std::size_t(best)]) best = int(j);

  std::vector<int> path(columns.size());
  path.back() = best;
  for (std::size_t i = columns.size() - 1; i > 0; --i) path[i - 1] = back[offset[i] + std::size_t(path[i])];
  return path;
}

}  // namespace maam
