#include "domains/navigation/value_iteration.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <thread>

#include "common/check.h"
#include "domains/navigation/navigation_domain.h"
#include "common/splitmix.h"
#include "domains/navigation/synthetic_city.h"
#include "domains/navigation/test_maps.h"

namespace cred {
namespace {

using ::testing::HasSubstr;

// Plain Dijkstra distances from `source` (forward) or to it (backward); the
// uniqueness check below needs all of them, not one path.
std::vector<double> Distances(const StreetGraph& g, const std::vector<double>& cost, int source, bool forward) {
  std::vector<std::vector<std::pair<int, double>>> adjacent(g.num_nodes());
  for (int e = 0; e < g.num_edges(); ++e) {
    const StreetEdge& edge = g.edges[e];
    if (forward) {
      adjacent[edge.from].push_back({edge.to, cost[e]});
    } else {
      adjacent[edge.to].push_back({edge.from, cost[e]});
    }
  }
  std::vector<double> dist(g.num_nodes(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[source] = 0.0;
  queue.push({0.0, source});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    for (const auto& [w, c] : adjacent[v])
      if (d + c < dist[w]) queue.push({dist[w] = d + c, w});
  }
  return dist;
}

struct Comparison {
  int plans = 0;
  int unique_paths = 0;
};

// For random all-negative w (and random θ), the value-iteration route costs
// exactly what Dijkstra's shortest path costs under edge cost −wᵀΦ(edge), and
// is that path whenever the shortest path is unique.
Comparison ExpectValueIterationMatchesDijkstra(const NavigationDomain& domain, int count, uint64_t seed) {
  const StreetGraph& g = domain.graph();
  SplitMix64 rng(seed);
  Comparison result;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd theta(domain.parameter_space().dim());
    for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
    const auto env = domain.MakeEnvironment(theta);
    Eigen::VectorXd w(domain.feature_dim());
    for (int c = 0; c < w.size(); ++c) w[c] = -std::abs(rng.Normal());
    w[0] -= 0.05;  // length always costs, so every edge reward is negative
    std::vector<double> cost = domain.EdgeRewards(*env, w);
    for (double& c : cost) c = -c;
    double best = 0.0;
    const std::vector<int> dijkstra = ShortestPathEdges(g, cost, domain.start_node(), domain.goal_node(), &best);
    const Trajectory plan = domain.Plan(*env, w);
    EXPECT_TRUE(plan.reached_goal) << plan.note;
    const double plan_cost = -w.dot(plan.features);
    const double tolerance = 1e-9 * (1.0 + best);
    ++result.plans;
    if (static_cast<int>(dijkstra.size()) > domain.horizon()) {
      // The shortest path is longer than H hops: VI may only do worse.
      EXPECT_GE(plan_cost, best - tolerance);
      continue;
    }
    EXPECT_NEAR(plan_cost, best, tolerance) << "w = " << w.transpose();
    // Unique iff no edge off the path lies on some shortest path.
    const std::vector<double> from_start = Distances(g, cost, domain.start_node(), true);
    const std::vector<double> to_goal = Distances(g, cost, domain.goal_node(), false);
    std::vector<char> on_path(g.num_edges(), 0);
    for (int e : dijkstra) on_path[e] = 1;
    bool unique = true;
    for (int e = 0; e < g.num_edges() && unique; ++e)
      if (!on_path[e] && from_start[g.edges[e].from] + cost[e] + to_goal[g.edges[e].to] <= best + 1e-7 * (1 + best))
        unique = false;
    if (!unique) continue;
    ++result.unique_paths;
    EXPECT_EQ(plan.states, domain.RouteTrajectory(*env, dijkstra).states) << "w = " << w.transpose();
  }
  return result;
}

TEST(ValueIteration, MatchesDijkstraOnTheDefaultMap) {
  const NavigationDomain domain(NavigationDomain::Options{});
  const Comparison c = ExpectValueIterationMatchesDijkstra(domain, 300, 11);
  EXPECT_GT(c.unique_paths, c.plans / 2);
}

TEST(ValueIteration, MatchesDijkstraOnSyntheticCities) {
  for (uint64_t seed : {1, 2, 3}) {
    SyntheticCityOptions city;
    city.blocks = 12;
    city.seed = seed;
    const NavigationDomain domain(MakeSyntheticCity(city), NavigationDomain::Options{});
    const Comparison c = ExpectValueIterationMatchesDijkstra(domain, 60, 100 + seed);
    EXPECT_GT(c.unique_paths, c.plans / 2) << "seed " << seed;
  }
}

TEST(ValueIteration, MatchesDijkstraOnAguascalientes) {
  const std::string path = testing::SharedMap("aguascalientes.osm.pbf");
  CRED_REQUIRE_MAP(path);
  NavigationDomain::Options options;
  options.map_path = path;
  const NavigationDomain domain(options);
  const Comparison c = ExpectValueIterationMatchesDijkstra(domain, 25, 5);
  EXPECT_GT(c.unique_paths, 0);
}

// Every walk of at most H steps from start that ends at the goal, by brute
// force; returns the best discounted reward.
double BestWalkValue(const StreetGraph& g, const std::vector<double>& reward, int start, int goal, int horizon,
                     double gamma) {
  double best = -std::numeric_limits<double>::infinity();
  std::function<void(int, int, double, double)> walk = [&](int node, int steps, double value, double discount) {
    if (node == goal) {
      best = std::max(best, value);
      return;
    }
    if (steps == horizon) return;
    for (int e = g.out_offsets[node]; e < g.out_offsets[node + 1]; ++e)
      walk(g.edges[e].to, steps + 1, value + discount * reward[e], discount * gamma);
  };
  walk(start, 0, 0.0, 1.0);
  return best;
}

double RouteValue(const std::vector<int>& edges, const std::vector<double>& reward, double gamma) {
  double value = 0.0, discount = 1.0;
  for (int e : edges) {
    value += discount * reward[e];
    discount *= gamma;
  }
  return value;
}

TEST(ValueIteration, FindsTheBestWalkForRewardsOfAnySign) {
  SyntheticCityOptions city;
  city.blocks = 2;
  city.missing_street_fraction = 0.0;
  const StreetGraph g = MakeSyntheticCity(city);
  SplitMix64 rng(3);
  for (double gamma : {1.0, 0.8}) {
    for (int horizon : {4, 7}) {
      const ValueIterationPlanner planner(g, 0, 8, {gamma, horizon});
      for (int trial = 0; trial < 20; ++trial) {
        std::vector<double> reward(g.num_edges());
        for (double& r : reward) r = 2.0 * rng.Uniform() - 1.0;
        const double best = BestWalkValue(g, reward, 0, 8, horizon, gamma);
        const ValueIterationPlanner::Policy policy = planner.Solve(reward);
        EXPECT_NEAR(policy.start_value, best, 1e-12);
        const ValueIterationPlanner::Route route = planner.GreedyRoute(policy);
        EXPECT_TRUE(route.reached_goal);
        EXPECT_LE(static_cast<int>(route.edges.size()), horizon);
        EXPECT_NEAR(RouteValue(route.edges, reward, gamma), best, 1e-12);
      }
    }
  }
}

TEST(ValueIteration, PositiveRewardsStillArriveWithinTheHorizon) {
  const NavigationDomain domain(NavigationDomain::Options{});
  const auto env = domain.MakeEnvironment(domain.default_theta());
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(domain.feature_dim()).normalized();
  const Trajectory plan = domain.Plan(*env, w);
  EXPECT_TRUE(plan.reached_goal);
  const int hops = static_cast<int>(plan.states.size()) - 1;
  EXPECT_LE(hops, domain.horizon());
  // Paid to drive, it drives further than the shortest route.
  EXPECT_GT(plan.features[0], 1.5 * domain.length_scale_m() / domain.length_unit_m());
  EXPECT_GT(hops, static_cast<int>(domain.default_shortest_path().size()));
}

TEST(ValueIteration, BreaksTiesByLowestEdgeIndex) {
  SyntheticCityOptions city;
  city.blocks = 3;
  city.missing_street_fraction = 0.0;
  const StreetGraph g = MakeSyntheticCity(city);
  const int goal = g.num_nodes() - 1;
  const ValueIterationPlanner planner(g, 0, goal, {1.0, 8});
  const ValueIterationPlanner::Policy policy = planner.Solve(std::vector<double>(g.num_edges(), 0.0));
  const ValueIterationPlanner::Route route = planner.GreedyRoute(policy);
  ASSERT_TRUE(route.reached_goal);
  // With every walk worth 0, each step takes the lowest-numbered edge that
  // still reaches the goal in time.
  int node = 0, steps_left = 8;
  for (int chosen : route.edges) {
    int expected = -1;
    for (int e = g.out_offsets[node]; e < g.out_offsets[node + 1] && expected < 0; ++e)
      if (g.edges[e].to == goal || planner.hops_to_goal(g.edges[e].to) <= steps_left - 1) expected = e;
    EXPECT_EQ(chosen, expected);
    node = g.edges[chosen].to;
    --steps_left;
  }
}

TEST(ValueIteration, ReportsAGoalBeyondTheHorizon) {
  SyntheticCityOptions city;
  city.blocks = 4;
  city.missing_street_fraction = 0.0;
  const StreetGraph g = MakeSyntheticCity(city);
  const ValueIterationPlanner planner(g, 0, g.num_nodes() - 1, {1.0, 7});  // 8 hops away
  const ValueIterationPlanner::Policy policy = planner.Solve(std::vector<double>(g.num_edges(), -1.0));
  EXPECT_EQ(policy.start_value, -std::numeric_limits<double>::infinity());
  const ValueIterationPlanner::Route route = planner.GreedyRoute(policy);
  EXPECT_FALSE(route.reached_goal);
  EXPECT_TRUE(route.edges.empty());
  EXPECT_EQ(planner.BestEdge(policy, 0, 7), -1);

  NavigationDomain::Options options;
  options.horizon = 2;
  const NavigationDomain domain(options);
  const Trajectory plan = domain.Plan(*domain.MakeEnvironment(domain.default_theta()),
                                      NavigationDomain::UserStudyWeights(domain.terrain_set()));
  EXPECT_FALSE(plan.reached_goal);
  EXPECT_THAT(plan.note, HasSubstr("horizon"));
  EXPECT_EQ(plan.states.size(), 1u);
}

TEST(ValueIteration, RejectsBadInput) {
  const StreetGraph g = MakeSyntheticCity({});
  EXPECT_THROW(ValueIterationPlanner(g, 0, 0, {1.0, 5}), InvalidArgument);
  EXPECT_THROW(ValueIterationPlanner(g, 0, g.num_nodes(), {1.0, 5}), InvalidArgument);
  EXPECT_THROW(ValueIterationPlanner(g, 0, 3, {0.0, 5}), InvalidArgument);
  EXPECT_THROW(ValueIterationPlanner(g, 0, 3, {1.5, 5}), InvalidArgument);
  EXPECT_THROW(ValueIterationPlanner(g, 0, 3, {1.0, 0}), InvalidArgument);
  const ValueIterationPlanner planner(g, 0, 3, {1.0, 5});
  EXPECT_THROW(planner.Solve(std::vector<double>(3, 0.0)), InvalidArgument);
  std::vector<double> reward(g.num_edges(), -1.0);
  reward[2] = std::nan("");
  EXPECT_THROW(planner.Solve(reward), InvalidArgument);
  EXPECT_THROW(planner.BestEdge({}, 0, 3), InvalidArgument);
}

TEST(ValueIteration, ConcurrentPlansAgreeWithSequentialOnes) {
  SyntheticCityOptions city;
  city.blocks = 15;
  const NavigationDomain domain(MakeSyntheticCity(city), NavigationDomain::Options{});
  const auto env = domain.MakeEnvironment(domain.default_theta());
  std::vector<Eigen::VectorXd> weights;
  SplitMix64 rng(9);
  for (int i = 0; i < 16; ++i) {
    Eigen::VectorXd w(domain.feature_dim());
    for (int c = 0; c < w.size(); ++c) w[c] = rng.Normal();
    weights.push_back(w.normalized());
  }
  std::vector<std::vector<int64_t>> sequential, concurrent(weights.size());
  for (const Eigen::VectorXd& w : weights) sequential.push_back(domain.Plan(*env, w).states);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (size_t i = t; i < weights.size(); i += 4) concurrent[i] = domain.Plan(*env, weights[i]).states;
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(concurrent, sequential);
}

}  // namespace
}  // namespace cred
