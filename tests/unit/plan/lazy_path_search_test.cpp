#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <thread>
#include <tuple>

#include "maam/plan/lazy_path_search.hpp"

namespace maam {
namespace {

int case_count(int fallback) {
  const char* env = std::getenv("MAAM_PROPERTY_CASES");
  return env ? std::max(1, std::atoi(env)) : fallback;
}

struct Graph {
  std::vector<CandidateColumn> columns;
  std::array<double, 2> start{};
  std::array<bool, 2> continuous{};
  std::set<std::pair<std::size_t, std::size_t>> bad_nodes;
  std::set<std::tuple<std::size_t, int, int>> bad_edges;  // (column of the edge's end, from, to)
};

//! The cheapest path over the good nodes (and the good edges, when `edges`), by enumeration.
double brute_force(const Graph& g, bool edges, std::vector<int>* best_path = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> path(g.columns.size(), 0);
  while (true) {
    bool ok = true;
    double cost = 0.0;
    for (std::size_t i = 0; i < path.size() && ok; ++i) {
      ok = !g.bad_nodes.count({i, std::size_t(path[i])});
      if (i > 0 && edges) ok = ok && !g.bad_edges.count({i, path[i - 1], path[i]});
      const auto& from = i == 0 ? g.start : g.columns[i - 1][std::size_t(path[i - 1])].rotary_rad;
      cost += rotary_distance(from, g.columns[i][std::size_t(path[i])].rotary_rad, g.continuous);
    }
    if (ok && cost < best) {
      best = cost;
      if (best_path) *best_path = path;
    }
    std::size_t i = 0;
    while (i < path.size() && ++path[i] == int(g.columns[i].size())) path[i++] = 0;
    if (i == path.size()) break;
  }
  return best;
}

Graph random_graph(std::mt19937_64& rng, double bad_node_share, double bad_edge_share) {
  std::uniform_real_distribution<double> angle(-kPi, kPi), u(0.0, 1.0);
  Graph g;
  g.columns.resize(std::size_t(1 + rng() % 6));
  for (std::size_t c = 0; c < g.columns.size(); ++c) {
    g.columns[c].resize(std::size_t(1 + rng() % 4));
    for (std::size_t j = 0; j < g.columns[c].size(); ++j) {
      g.columns[c][j].rotary_rad = {angle(rng), 3.0 * angle(rng)};
      if (u(rng) < bad_node_share) g.bad_nodes.insert({c, j});
      if (c > 0)
        for (std::size_t a = 0; a < g.columns[c - 1].size(); ++a)
          if (u(rng) < bad_edge_share) g.bad_edges.insert({c, int(a), int(j)});
    }
  }
  g.start = {angle(rng), angle(rng)};
  g.continuous = {rng() % 2 == 0, true};
  return g;
}

//! Runs the search with filters that count every question, failing on a repeated one.
LazyPathResult search(const Graph& g, const ForEach& for_each = {}, std::size_t batch = 3,
                      std::size_t* questions = nullptr) {
  std::map<std::pair<std::size_t, std::size_t>, int> node_asks;
  std::map<std::tuple<std::size_t, std::size_t, std::size_t>, int> edge_asks;
  std::mutex asks;
  const NodeFilter node_ok = [&](std::size_t c, std::size_t j) {
    const std::lock_guard lock(asks);
    const int asked = ++node_asks[{c, j}];
    EXPECT_EQ(asked, 1) << "node asked twice";
    return !g.bad_nodes.count({c, j});
  };
  const EdgeFilter edge_ok = [&](std::size_t c, std::size_t a, std::size_t b) {
    const std::lock_guard lock(asks);
    const int asked = ++edge_asks[{c, a, b}];
    EXPECT_EQ(asked, 1) << "edge asked twice";
    EXPECT_LT(a, g.columns[c].size());
    EXPECT_LT(b, g.columns[c + 1].size());
    return !g.bad_edges.count({c + 1, int(a), int(b)});
  };
  LazyPathResult r = lazy_shortest_path(g.columns, g.start, g.continuous, node_ok, edge_ok, for_each, batch);
  EXPECT_EQ(r.nodes_checked, node_asks.size());
  EXPECT_EQ(r.edges_checked, edge_asks.size());
  if (questions) *questions = node_asks.size() + edge_asks.size();
  return r;
}

double cost_of(const Graph& g, const std::vector<int>& picks) {
  double cost = 0.0;
  for (std::size_t i = 0; i < picks.size(); ++i)
    cost += rotary_distance(i == 0 ? g.start : g.columns[i - 1][std::size_t(picks[i - 1])].rotary_rad,
                            g.columns[i][std::size_t(picks[i])].rotary_rad, g.continuous);
  return cost;
}

TEST(LazyPathSearch, MatchesEnumerationOverTheFreeNodesAndEdges) {
  std::mt19937_64 rng(20261215);
  const int cases = case_count(1500);
  int blocked_nodes = 0, blocked_edges = 0, found = 0;
  for (int c = 0; c < cases; ++c) {
    const Graph g = random_graph(rng, 0.25, 0.3);
    const LazyPathResult r = search(g);
    const double expected = brute_force(g, true);
    // The first column with no good node, if any.
    std::optional<std::size_t> first_bad;
    for (std::size_t i = 0; i < g.columns.size() && !first_bad; ++i) {
      std::size_t bad = 0;
      for (std::size_t j = 0; j < g.columns[i].size(); ++j) bad += g.bad_nodes.count({i, j});
      if (bad == g.columns[i].size()) first_bad = i;
    }
    if (first_bad) {
      ++blocked_nodes;
      EXPECT_EQ(r.no_free_node, first_bad) << "case " << c;
      EXPECT_TRUE(r.picks.empty()) << "case " << c;
      continue;
    }
    ASSERT_FALSE(r.no_free_node) << "case " << c;
    ASSERT_EQ(r.picks.size(), g.columns.size()) << "case " << c;
    for (std::size_t i = 0; i < r.picks.size(); ++i)
      EXPECT_FALSE(g.bad_nodes.count({i, std::size_t(r.picks[i])})) << "case " << c << " column " << i;
    if (std::isinf(expected)) {
      // No chain of good edges: the cheapest path over the good nodes, its bad edges listed.
      ++blocked_edges;
      EXPECT_TRUE(r.edges_blocked) << "case " << c;
      EXPECT_NEAR(cost_of(g, r.picks), brute_force(g, false), 1e-9) << "case " << c;
      std::vector<std::size_t> bad;
      for (std::size_t i = 1; i < r.picks.size(); ++i)
        if (g.bad_edges.count({i, r.picks[i - 1], r.picks[i]})) bad.push_back(i);
      EXPECT_EQ(r.failing_edges, bad) << "case " << c;
      EXPECT_FALSE(bad.empty()) << "case " << c;
      continue;
    }
    ++found;
    EXPECT_FALSE(r.edges_blocked) << "case " << c;
    EXPECT_TRUE(r.failing_edges.empty()) << "case " << c;
    for (std::size_t i = 1; i < r.picks.size(); ++i)
      EXPECT_FALSE(g.bad_edges.count({i, r.picks[i - 1], r.picks[i]})) << "case " << c << " edge " << i;
    EXPECT_NEAR(cost_of(g, r.picks), expected, 1e-9) << "case " << c;
  }
  // The draws reach all three outcomes.
  EXPECT_GT(blocked_nodes, cases / 50);
  EXPECT_GT(blocked_edges, cases / 50);
  EXPECT_GT(found, cases / 4);
}

TEST(LazyPathSearch, AsksOnlyAboutThePathWhenEverythingIsFree) {
  // Two IK branches per waypoint, far apart: the search never looks at the branch it does not take.
  Graph g;
  g.continuous = {false, true};
  for (int i = 0; i < 200; ++i) {
    CandidateNode a, b;
    a.rotary_rad = {0.3 + 1e-3 * i, 0.01 * i};
    b.rotary_rad = {-0.3 - 1e-3 * i, 0.01 * i + kPi};
    g.columns.push_back({a, b});
  }
  std::size_t questions = 0;
  const LazyPathResult r = search(g, {}, 16, &questions);
  ASSERT_EQ(r.picks.size(), g.columns.size());
  EXPECT_TRUE(std::all_of(r.picks.begin(), r.picks.end(), [](int p) { return p == 0; }));
  EXPECT_EQ(r.nodes_checked, g.columns.size());
  EXPECT_EQ(r.edges_checked, g.columns.size() - 1);
  EXPECT_EQ(questions, 2 * g.columns.size() - 1);
}

TEST(LazyPathSearch, ParallelBatchesAskTheSameQuestionsAndFindTheSamePath) {
  std::mt19937_64 rng(77);
  // Runs a batch's bodies on two threads, the second taking every other one from the back.
  const ForEach two_threads = [](std::size_t count, const std::function<void(std::size_t)>& body) {
    std::thread other([&] {
      for (std::size_t k = count; k-- > 0;)
        if (k % 2 == 1) body(k);
    });
    for (std::size_t k = 0; k < count; k += 2) body(k);
    other.join();
  };
  for (int c = 0; c < case_count(300); ++c) {
    const Graph g = random_graph(rng, 0.2, 0.2);
    std::size_t sequential_questions = 0, parallel_questions = 0;
    const LazyPathResult a = search(g, {}, 4, &sequential_questions);
    const LazyPathResult b = search(g, two_threads, 4, &parallel_questions);
    EXPECT_EQ(a.picks, b.picks) << "case " << c;
    EXPECT_EQ(a.no_free_node, b.no_free_node) << "case " << c;
    EXPECT_EQ(a.failing_edges, b.failing_edges) << "case " << c;
    EXPECT_EQ(sequential_questions, parallel_questions) << "case " << c;
  }
}

}  // namespace
}  // namespace maam
