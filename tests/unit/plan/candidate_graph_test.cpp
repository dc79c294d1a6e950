#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <random>

#include "maam/plan/candidate_graph.hpp"

namespace maam {
namespace {

int case_count(int fallback) {
  const char* env = std::getenv("MAAM_PROPERTY_CASES");
  return env ? std::max(1, std::atoi(env)) : fallback;
}

double path_cost(const std::vector<CandidateColumn>& columns, const std::vector<int>& path,
                 const std::array<double, 2>& start, const std::array<bool, 2>& continuous) {
  double c = rotary_distance(start, columns[0][std::size_t(path[0])].rotary_rad, continuous);
  for (std::size_t i = 1; i < columns.size(); ++i)
    c += rotary_distance(columns[i - 1][std::size_t(path[i - 1])].rotary_rad,
                         columns[i][std::size_t(path[i])].rotary_rad, continuous);
  return c;
}

//! Every path, enumerated: the reference the dynamic program must match.
double brute_force(const std::vector<CandidateColumn>& columns, const std::array<double, 2>& start,
                   const std::array<bool, 2>& continuous) {
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> path(columns.size(), 0);
  while (true) {
    best = std::min(best, path_cost(columns, path, start, continuous));
    std::size_t i = 0;
    while (i < columns.size() && ++path[i] == int(columns[i].size())) path[i++] = 0;
    if (i == columns.size()) break;
  }
  return best;
}

TEST(CandidateGraph, ShortestPathEqualsBruteForceOnRandomGraphs) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_int_distribution<int> size(1, 4);
  std::uniform_int_distribution<int> length(1, 6);
  const int cases = case_count(500);
  for (int c = 0; c < cases; ++c) {
    std::vector<CandidateColumn> columns(std::size_t(length(rng)));
    for (auto& column : columns) {
      column.resize(std::size_t(size(rng)));
      for (auto& node : column) node.rotary_rad = {angle(rng), 3.0 * angle(rng)};
    }
    const std::array<bool, 2> continuous{c % 2 == 0, true};
    const std::array<double, 2> start{angle(rng), angle(rng)};
    const std::vector<int> dp = shortest_path(columns, start, continuous);
    const double expected = brute_force(columns, start, continuous);
    ASSERT_EQ(dp.size(), columns.size()) << "case " << c;
    EXPECT_NEAR(path_cost(columns, dp, start, continuous), expected, 1e-9) << "case " << c;
  }
}

TEST(CandidateGraph, WindingAwareDistanceAndTies) {
  const std::array<bool, 2> continuous{false, true};
  EXPECT_NEAR(rotary_distance({0.0, deg_to_rad(179)}, {0.0, deg_to_rad(-179)}, continuous), deg_to_rad(2), 1e-12);
  EXPECT_NEAR(rotary_distance({deg_to_rad(179), 0.0}, {deg_to_rad(-179), 0.0}, continuous), deg_to_rad(358), 1e-12);
  // Two equal-cost nodes: the lower index wins, every time.
  CandidateNode a, b;
  a.rotary_rad = {0.0, 0.1};
  b.rotary_rad = {0.0, -0.1};
  std::vector<CandidateColumn> columns{{a, b}};
  for (int i = 0; i < 3; ++i) EXPECT_EQ(shortest_path(columns, {0.0, 0.0}, continuous), std::vector<int>{0});
  columns.push_back({});
  EXPECT_TRUE(shortest_path(columns, {0.0, 0.0}, continuous).empty());
}

}  // namespace
}  // namespace maam
