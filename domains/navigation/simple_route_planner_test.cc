#include "domains/navigation/simple_route_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>

#include "common/check.h"
#include "common/splitmix.h"
#include "domains/navigation/osm_import.h"
#include "domains/navigation/synthetic_city.h"
#include "domains/navigation/test_maps.h"

namespace cred {
namespace {

using ::testing::HasSubstr;

double EdgeMeters(const StreetGraph& g, int e) { return g.segments[g.edges[e].segment].length_m; }

// Brute force: every simple route from the end of `prefix` to the goal that
// avoids the prefix's nodes and keeps the total length within max_length_m
// (only the length prunes). Returns the best total reward, −∞ when none.
struct BruteForce {
  const StreetGraph& g;
  const std::vector<double>& reward;
  int goal;
  double max_length_m;
  std::vector<char> visited;
  double best = -std::numeric_limits<double>::infinity();
  int64_t routes = 0;

  void Walk(int v, double length, double value) {
    if (v == goal) {
      ++routes;
      best = std::max(best, value);
      return;
    }
    for (int e = g.out_offsets[v]; e < g.out_offsets[v + 1]; ++e) {
      const int u = g.edges[e].to;
      const double l = length + EdgeMeters(g, e);
      if (visited[u] || l > max_length_m * (1 + 1e-9)) continue;
      visited[u] = 1;
      Walk(u, l, value + reward[e]);
      visited[u] = 0;
    }
  }
};

BruteForce Enumerate(const StreetGraph& g, const std::vector<double>& reward, int start, int goal,
                     double max_length_m, const std::vector<int>& prefix = {}) {
  BruteForce b{g, reward, goal, max_length_m, std::vector<char>(g.num_nodes(), 0)};
  int v = start;
  double length = 0.0, value = 0.0;
  b.visited[v] = 1;
  for (int e : prefix) {
    v = g.edges[e].to;
    b.visited[v] = 1;
    length += EdgeMeters(g, e);
    value += reward[e];
  }
  b.Walk(v, length, value);
  return b;
}

// A route is simple, starts at start, ends at goal, fits the bound and its
// reported reward and length are its own.
void ExpectValidRoute(const StreetGraph& g, const SimpleRoutePlanner& planner, const std::vector<double>& reward,
                      const SimpleRoutePlanner::Route& route) {
  std::vector<char> seen(g.num_nodes(), 0);
  int v = planner.start();
  seen[v] = 1;
  double length = 0.0, value = 0.0;
  for (int e : route.edges) {
    ASSERT_EQ(g.edges[e].from, v);
    v = g.edges[e].to;
    ASSERT_FALSE(seen[v]) << "node " << g.nodes[v].id << " visited twice";
    seen[v] = 1;
    length += EdgeMeters(g, e);
    value += reward[e];
  }
  EXPECT_EQ(v, planner.goal());
  EXPECT_LE(length, planner.max_length_m() * (1 + 1e-9));
  EXPECT_NEAR(route.length_m, length, 1e-9 * length);
  EXPECT_NEAR(route.reward, value, 1e-9 * (1 + std::abs(value)));
}

// Rewards of the navigation kind: length × (w₀ + w_terrain), terrain drawn
// per segment from five types, w a random unit vector (any signs). Every
// fourth draw instead gives each edge its own random reward per metre.
std::vector<double> RandomRewards(const StreetGraph& g, SplitMix64& rng, int draw) {
  std::vector<double> reward(g.num_edges());
  if (draw % 4 == 3) {
    for (int e = 0; e < g.num_edges(); ++e) reward[e] = rng.Normal() * EdgeMeters(g, e);
    return reward;
  }
  double w[6], norm = 0.0;
  for (double& x : w) {
    x = rng.Normal();
    norm += x * x;
  }
  for (double& x : w) x /= std::sqrt(norm);
  std::vector<int> terrain(g.segments.size());
  for (int& t : terrain) t = rng.Below(5);
  for (int e = 0; e < g.num_edges(); ++e)
    reward[e] = EdgeMeters(g, e) * (w[0] + w[1 + terrain[g.edges[e].segment]]);
  return reward;
}

double ShortestMeters(const StreetGraph& g, int start, int goal) {
  std::vector<double> meters(g.num_edges());
  for (int e = 0; e < g.num_edges(); ++e) meters[e] = EdgeMeters(g, e);
  double length = 0.0;
  ShortestPathEdges(g, meters, start, goal, &length);
  return length;
}

// Best() against brute force for `draws` random rewards; returns how many
// draws had some positive reward (the hard, longest-path-like case).
int ExpectExact(const StreetGraph& g, int start, int goal, double factor, int draws, uint64_t seed) {
  const double bound = factor * ShortestMeters(g, start, goal);
  const SimpleRoutePlanner planner(g, start, goal, bound);
  SplitMix64 rng(seed);
  int positive = 0;
  for (int i = 0; i < draws; ++i) {
    const std::vector<double> reward = RandomRewards(g, rng, i);
    positive += *std::max_element(reward.begin(), reward.end()) > 0.0;
    const BruteForce brute = Enumerate(g, reward, start, goal, bound);
    const SimpleRoutePlanner::Route route = planner.Best(reward);
    ExpectValidRoute(g, planner, reward, route);
    EXPECT_NEAR(route.reward, brute.best, 1e-9 * (1 + std::abs(brute.best)))
        << "draw " << i << ", " << brute.routes << " routes";
  }
  return positive;
}

TEST(SimpleRoutePlanner, MatchesBruteForceOnTheDefaultMap) {
  const StreetGraph g = LoadStreetGraph(kDefaultMapPath);
  // The domain's default pair (corner to far corner) and a few others.
  SplitMix64 rng(3);
  for (int pair = 0; pair < 4; ++pair) {
    const int start = rng.Below(g.num_nodes());
    int goal = rng.Below(g.num_nodes());
    if (goal == start) goal = (start + 1) % g.num_nodes();
    for (double factor : {1.0, 1.3, 2.0}) {
      const int positive = ExpectExact(g, start, goal, factor, 60, 10 * pair + static_cast<uint64_t>(factor * 10));
      EXPECT_GT(positive, 20);
    }
  }
}

TEST(SimpleRoutePlanner, MatchesBruteForceOnSyntheticCities) {
  for (uint64_t seed : {1, 2, 3, 4}) {
    SyntheticCityOptions city;
    city.blocks = 4;
    city.seed = seed;
    city.missing_street_fraction = 0.15;
    const StreetGraph g = MakeSyntheticCity(city);
    for (double factor : {1.2, 1.6, 3.0}) {
      ExpectExact(g, 0, g.num_nodes() - 1, factor, 60, seed * 100 + static_cast<uint64_t>(factor * 10));
      ExpectExact(g, g.num_nodes() / 2, 1, factor, 30, seed * 1000 + static_cast<uint64_t>(factor * 10));
    }
  }
}

// A full 6 × 6 grid with a loose bound: searches of thousands of nodes, so
// finished subtrees are remembered and later prefixes cut by them, and some
// searches outgrow the plain first search (2000 nodes) and go on in
// aspiration rounds.
TEST(SimpleRoutePlanner, MatchesBruteForceOnAFullGrid) {
  SyntheticCityOptions city;
  city.blocks = 5;
  city.missing_street_fraction = 0.0;
  const StreetGraph g = MakeSyntheticCity(city);
  const int goal = g.num_nodes() - 1;
  const double bound = 1.6 * ShortestMeters(g, 0, goal);
  const SimpleRoutePlanner planner(g, 0, goal, bound);
  SplitMix64 rng(7);
  int64_t most = 0;
  for (int i = 0; i < 24; ++i) {
    const std::vector<double> reward = RandomRewards(g, rng, i);
    const BruteForce brute = Enumerate(g, reward, 0, goal, bound);
    const SimpleRoutePlanner::Route route = planner.Best(reward);
    ExpectValidRoute(g, planner, reward, route);
    EXPECT_NEAR(route.reward, brute.best, 1e-9 * (1 + std::abs(brute.best))) << "draw " << i;
    most = std::max(most, route.expansions);
  }
  EXPECT_GT(most, 2000);
}

// With rewards ≤ 0 the answer is the Dijkstra route on cost −r when it fits.
TEST(SimpleRoutePlanner, NonPositiveRewardsGiveTheDijkstraRoute) {
  SyntheticCityOptions city;
  city.blocks = 12;
  const StreetGraph g = MakeSyntheticCity(city);
  const int start = 0, goal = g.num_nodes() - 1;
  const SimpleRoutePlanner planner(g, start, goal, 1e9);
  SplitMix64 rng(5);
  for (int i = 0; i < 20; ++i) {
    std::vector<double> reward(g.num_edges()), cost(g.num_edges());
    for (int e = 0; e < g.num_edges(); ++e) cost[e] = -(reward[e] = -rng.Uniform() * EdgeMeters(g, e));
    double best = 0.0;
    ShortestPathEdges(g, cost, start, goal, &best);
    const SimpleRoutePlanner::Route route = planner.Best(reward);
    EXPECT_NEAR(route.reward, -best, 1e-9 * best);
    EXPECT_EQ(route.expansions, 1) << "the incumbent is optimal, so the root's children are all cut";
  }
}

TEST(SimpleRoutePlanner, CompletionsAndContinuationsMatchBruteForce) {
  SyntheticCityOptions city;
  city.blocks = 4;
  city.seed = 7;
  const StreetGraph g = MakeSyntheticCity(city);
  const int start = 0, goal = g.num_nodes() - 1;
  const double bound = 1.5 * ShortestMeters(g, start, goal);
  const SimpleRoutePlanner planner(g, start, goal, bound);
  SplitMix64 rng(8);
  int checked = 0;
  for (int walk = 0; walk < 40; ++walk) {
    const std::vector<double> reward = RandomRewards(g, rng, walk);
    std::vector<int> prefix;
    int v = start;
    while (v != goal) {
      const std::vector<int> next = planner.Continuations(prefix);
      // Every edge out of v, allowed or not, against brute force.
      for (int e = g.out_offsets[v]; e < g.out_offsets[v + 1]; ++e) {
        std::vector<int> longer = prefix;
        longer.push_back(e);
        bool revisits = g.edges[e].to == start;
        for (int p : prefix) revisits |= g.edges[p].to == g.edges[e].to;
        const bool allowed = std::find(next.begin(), next.end(), e) != next.end();
        const bool possible = !revisits && Enumerate(g, reward, start, goal, bound, longer).routes > 0;
        EXPECT_EQ(allowed, possible) << "edge " << e << " after " << prefix.size() << " edges";
      }
      ASSERT_FALSE(next.empty());
      const SimpleRoutePlanner::Route completion = planner.BestCompletion(reward, prefix);
      ExpectValidRoute(g, planner, reward, completion);
      ASSERT_GE(completion.edges.size(), prefix.size());
      EXPECT_TRUE(std::equal(prefix.begin(), prefix.end(), completion.edges.begin()));
      const double brute = Enumerate(g, reward, start, goal, bound, prefix).best;
      EXPECT_NEAR(completion.reward, brute, 1e-9 * (1 + std::abs(brute)));
      ++checked;
      prefix.push_back(next[rng.Below(static_cast<int>(next.size()))]);
      v = g.edges[prefix.back()].to;
    }
    EXPECT_TRUE(planner.Continuations(prefix).empty());
  }
  EXPECT_GT(checked, 200);
}

// A square with a long dead-end stub: rewarding the stub must not lure the
// route onto it, and the stub's nodes are not searched.
TEST(SimpleRoutePlanner, NeverEntersADeadEnd) {
  std::vector<StreetNode> nodes;
  for (int i = 0; i < 7; ++i) nodes.push_back({i + 1, {37.80 + 0.001 * (i % 2), -122.30 + 0.001 * (i / 2)}});
  auto segment = [](int a, int b) {
    StreetSegment s;
    s.from = a;
    s.to = b;
    return s;
  };
  // Square 0-1-3-2-0, stub 1-4-5-6.
  std::vector<StreetSegment> segments = {segment(0, 1), segment(1, 3), segment(0, 2), segment(2, 3),
                                         segment(1, 4), segment(4, 5), segment(5, 6)};
  for (StreetSegment& s : segments) {
    s.geometry = {nodes[s.from].position, nodes[s.to].position};
    s.length_m = HaversineMeters(s.geometry[0], s.geometry[1]);
  }
  const StreetGraph g = MakeStreetGraph(nodes, segments, "square with a stub", "");
  const SimpleRoutePlanner planner(g, g.FindNode(1), g.FindNode(4), 100.0 * ShortestMeters(g, 0, 3));
  EXPECT_EQ(planner.num_route_nodes(), 4);
  std::vector<double> reward(g.num_edges());
  for (int e = 0; e < g.num_edges(); ++e) reward[e] = g.edges[e].segment >= 4 ? 1000.0 : -1.0;
  const SimpleRoutePlanner::Route route = planner.Best(reward);
  ExpectValidRoute(g, planner, reward, route);
  EXPECT_EQ(route.edges.size(), 2u);
}

TEST(SimpleRoutePlanner, ConcurrentCallsAgree) {
  SyntheticCityOptions city;
  city.blocks = 8;
  const StreetGraph g = MakeSyntheticCity(city);
  const SimpleRoutePlanner planner(g, 0, g.num_nodes() - 1, 1.4 * ShortestMeters(g, 0, g.num_nodes() - 1));
  SplitMix64 rng(9);
  std::vector<std::vector<double>> rewards;
  for (int i = 0; i < 8; ++i) rewards.push_back(RandomRewards(g, rng, i));
  std::vector<std::vector<int>> serial, parallel(rewards.size());
  for (const auto& r : rewards) serial.push_back(planner.Best(r).edges);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < rewards.size(); ++i)
    threads.emplace_back([&, i] { parallel[i] = planner.Best(rewards[i]).edges; });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(serial, parallel);
}

TEST(SimpleRoutePlanner, RejectsBadInput) {
  SyntheticCityOptions city;
  city.blocks = 3;
  const StreetGraph g = MakeSyntheticCity(city);
  const int goal = g.num_nodes() - 1;
  const double shortest = ShortestMeters(g, 0, goal);
  EXPECT_THROW(SimpleRoutePlanner(g, 0, 0, 1e6), InvalidArgument);
  EXPECT_THROW(SimpleRoutePlanner(g, -1, goal, 1e6), InvalidArgument);
  try {
    SimpleRoutePlanner(g, 0, goal, 0.9 * shortest);
    ADD_FAILURE() << "a bound below the shortest route was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("below the shortest"));
  }
  const SimpleRoutePlanner planner(g, 0, goal, 1.5 * shortest);
  EXPECT_THROW(planner.Best(std::vector<double>(3, 0.0)), InvalidArgument);
  std::vector<double> reward(g.num_edges(), -1.0);
  reward[2] = std::nan("");
  EXPECT_THROW(planner.Best(reward), InvalidArgument);
  reward[2] = -1.0;
  // A prefix that turns back on itself.
  const int e = g.out_offsets[0];
  int back = -1;
  for (int c = g.out_offsets[g.edges[e].to]; c < g.out_offsets[g.edges[e].to + 1]; ++c)
    if (g.edges[c].to == 0) back = c;
  ASSERT_GE(back, 0);
  EXPECT_THROW(planner.BestCompletion(reward, {e, back}), InvalidArgument);
  EXPECT_THROW(planner.Continuations({back}), InvalidArgument);
}

}  // namespace
}  // namespace cred
