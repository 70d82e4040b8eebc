#include "domains/navigation/map_svg.h"
#include "domains/navigation/navigation_domain.h"

#include <expat.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <thread>

#include "common/check.h"
#include "common/splitmix.h"
#include "domains/navigation/synthetic_city.h"
#include "domains/navigation/test_maps.h"

namespace cred {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;

NavigationDomain::Options Defaults() { return {}; }

const NavigationDomain& DefaultDomain() {
  static const NavigationDomain domain(Defaults());
  return domain;
}

StreetGraph SmallCity(uint64_t seed = 1) {
  SyntheticCityOptions city;
  city.blocks = 12;
  city.seed = seed;
  return MakeSyntheticCity(city);
}

int TerrainIndex(const NavigationDomain& d, const std::string& name) {
  for (int t = 0; t < d.terrain_set().size(); ++t)
    if (d.terrain_set().types[t].name == name) return t;
  return -1;
}

Eigen::VectorXd UniformTheta(const NavigationDomain& d, int terrain) {
  return Eigen::VectorXd::Constant(d.parameter_space().dim(), d.terrain_set().ThetaOf(terrain));
}

// A trajectory is a simple route along graph edges from the start to the goal
// (no intersection twice), no longer than the bound, with terrain distances
// summing to the length (with an unreported terrain, the reported ones sum to
// at most it).
void ExpectValidWalk(const NavigationDomain& d, const Trajectory& t) {
  const StreetGraph& g = d.graph();
  ASSERT_FALSE(t.states.empty());
  EXPECT_EQ(t.states.front(), g.nodes[d.start_node()].id);
  EXPECT_LE(t.features[0] * d.length_unit_m(), d.max_length_m() * (1 + 1e-9));
  EXPECT_EQ(std::set<int64_t>(t.states.begin(), t.states.end()).size(), t.states.size())
      << "the route visits an intersection twice";
  for (size_t i = 0; i + 1 < t.states.size(); ++i) {
    const int a = g.FindNode(t.states[i]), b = g.FindNode(t.states[i + 1]);
    ASSERT_GE(a, 0);
    EXPECT_NE(a, d.goal_node()) << "the walk went on past the goal";
    bool adjacent = false;
    for (int e = g.out_offsets[a]; e < g.out_offsets[a + 1]; ++e) adjacent |= g.edges[e].to == b;
    EXPECT_TRUE(adjacent) << t.states[i] << " -> " << t.states[i + 1];
  }
  EXPECT_TRUE(t.reached_goal);
  EXPECT_EQ(t.states.back(), g.nodes[d.goal_node()].id);
  EXPECT_EQ(t.note, "");
  ASSERT_EQ(t.features.size(), d.feature_dim());
  const bool all_reported = d.feature_dim() == d.terrain_set().size() + 1;
  if (all_reported) {
    EXPECT_NEAR(t.features.tail(d.feature_dim() - 1).sum(), t.features[0], 1e-12);
  } else {
    EXPECT_LE(t.features.tail(d.feature_dim() - 1).sum(), t.features[0] + 1e-12);
  }
  EXPECT_GE(t.features.minCoeff(), 0.0);
  EXPECT_GE(t.path.size(), t.states.size());
}

TEST(NavigationDomain, ExposesTheUserStudyFeaturesAndSixStretches) {
  const NavigationDomain& d = DefaultDomain();
  EXPECT_EQ(d.name(), "navigation");
  EXPECT_THAT(d.feature_names(), ElementsAre("length", "paved", "grass", "asphalt", "concrete"));
  const ParameterSpace& space = d.parameter_space();
  ASSERT_EQ(space.dim(), 6);
  EXPECT_EQ(space.names.size(), 6u);
  EXPECT_EQ(space.names[0], "stretch_1_terrain");
  EXPECT_THAT(space.descriptions[2], HasSubstr("stretch 3 of 6"));
  EXPECT_THAT(space.descriptions[2], HasSubstr("asphalt"));
  EXPECT_EQ(space.lower, Eigen::VectorXd::Zero(6));
  EXPECT_EQ(space.upper, Eigen::VectorXd::Ones(6));
  // Stretches are non-empty, consecutive and cover the shortest path once.
  std::vector<int> covered;
  for (const std::vector<int>& stretch : d.theta_stretches()) {
    EXPECT_FALSE(stretch.empty());
    covered.insert(covered.end(), stretch.begin(), stretch.end());
  }
  std::vector<int> path_segments;
  for (int e : d.default_shortest_path()) path_segments.push_back(d.graph().edges[e].segment);
  EXPECT_EQ(covered, path_segments);

  NavigationDomain::Options full;
  full.terrain_set = FullTerrainSet();
  EXPECT_THAT(NavigationDomain(full).feature_names(),
              ElementsAre("length", "paved", "grass", "asphalt", "concrete", "brick"));
}

// The 2-core of the street graph by peeling, written independently of the
// domain's: node indices with at least two distinct neighbours left.
std::vector<int> TwoCoreOf(const StreetGraph& g) {
  std::vector<std::set<int>> neighbours(g.num_nodes());
  for (const StreetEdge& e : g.edges) {
    neighbours[e.from].insert(e.to);
    neighbours[e.to].insert(e.from);
  }
  for (bool peeled = true; peeled;) {
    peeled = false;
    for (int v = 0; v < g.num_nodes(); ++v) {
      if (neighbours[v].size() != 1) continue;
      neighbours[*neighbours[v].begin()].erase(v);
      neighbours[v].clear();
      peeled = true;
    }
  }
  std::vector<int> core;
  for (int v = 0; v < g.num_nodes(); ++v)
    if (!neighbours[v].empty()) core.push_back(v);
  return core;
}

// Defaults: the 2-core intersection farthest from the centre of all
// intersections, and the 2-core intersection farthest from it.
TEST(NavigationDomain, DefaultStartAndGoalAreDeterministicAndFarApartInTheTwoCore) {
  const NavigationDomain& d = DefaultDomain();
  const StreetGraph& g = d.graph();
  const std::vector<int> core = TwoCoreOf(g);
  EXPECT_EQ(core.size(), 35u);  // West Oakland: 14 of 49 intersections are dead-end chains
  LatLon centre;
  for (const StreetNode& n : g.nodes) {
    centre.lat += n.position.lat / g.num_nodes();
    centre.lon += n.position.lon / g.num_nodes();
  }
  double from_centre = 0.0, from_start = 0.0;
  for (int v : core) {
    from_centre = std::max(from_centre, HaversineMeters(centre, g.nodes[v].position));
    from_start = std::max(from_start, HaversineMeters(g.nodes[d.start_node()].position, g.nodes[v].position));
  }
  EXPECT_TRUE(std::count(core.begin(), core.end(), d.start_node()));
  EXPECT_TRUE(std::count(core.begin(), core.end(), d.goal_node()));
  EXPECT_DOUBLE_EQ(HaversineMeters(centre, g.nodes[d.start_node()].position), from_centre);
  EXPECT_DOUBLE_EQ(HaversineMeters(g.nodes[d.start_node()].position, g.nodes[d.goal_node()].position), from_start);
  EXPECT_EQ(g.nodes[d.start_node()].id, 667607484);
  EXPECT_EQ(g.nodes[d.goal_node()].id, 53055513);
  EXPECT_EQ(d.default_shortest_path().size(), 12u);
  EXPECT_NEAR(d.length_scale_m(), 614.8, 0.1);
  EXPECT_NEAR(d.max_length_m(), 1.2 * d.length_scale_m(), 1e-9);
}

TEST(NavigationDomain, StartAndGoalByIdOrCoordinates) {
  const StreetGraph& g = DefaultDomain().graph();
  NavigationDomain::Options options;
  options.start = NodeSpec::Id(g.nodes[3].id);
  options.goal = NodeSpec::At(g.nodes[40].position.lat + 1e-5, g.nodes[40].position.lon - 1e-5);
  options.num_segments = 1;
  const NavigationDomain d(options);
  EXPECT_EQ(d.start_node(), 3);
  EXPECT_EQ(d.goal_node(), 40);
  EXPECT_EQ(d.graph().nodes[d.start_node()].id, g.nodes[3].id);

  options.goal.reset();  // only the start: the goal is the 2-core node farthest from it
  const NavigationDomain only_start(options);
  double farthest = 0.0;
  for (int v : TwoCoreOf(g)) farthest = std::max(farthest, HaversineMeters(g.nodes[v].position, g.nodes[3].position));
  EXPECT_DOUBLE_EQ(HaversineMeters(g.nodes[only_start.goal_node()].position, g.nodes[3].position), farthest);

  options.goal = NodeSpec::Id(12345);
  try {
    NavigationDomain bad(options);
    ADD_FAILURE() << "an unknown node id was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("12345"));
  }
  options.goal = options.start;
  EXPECT_THROW(NavigationDomain bad(options), InvalidArgument);
  options.goal = NodeSpec::At(123.0, 0.0);
  EXPECT_THROW(NavigationDomain bad(options), InvalidArgument);
  options.goal = NodeSpec{g.nodes[5].id, LatLon{37.8, -122.3}};
  EXPECT_THROW(NavigationDomain bad(options), InvalidArgument);
}

TEST(NavigationDomain, RejectsBadOptions) {
  auto expect_bad = [](const NavigationDomain::Options& options) {
    EXPECT_THROW(NavigationDomain bad(options), InvalidArgument);
  };
  NavigationDomain::Options options;
  options.num_segments = 0;
  expect_bad(options);
  options = {};
  options.num_segments = 13;  // the shortest path has 12 segments
  expect_bad(options);
  options = {};
  for (double factor : {0.99, 101.0, std::numeric_limits<double>::quiet_NaN()}) {
    options = {};
    options.max_length_factor = factor;
    expect_bad(options);
  }
  for (double detour : {-1.0, 1.1e7, std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity()}) {
    options = {};
    options.max_detour_m = detour;
    expect_bad(options);
  }
  options = {};
  options.terrain_set.types.clear();
  expect_bad(options);
  for (double unit : {0.0, -50.0, std::numeric_limits<double>::quiet_NaN(),
                      std::numeric_limits<double>::infinity()}) {
    options = {};
    options.length_unit_m = unit;
    expect_bad(options);
  }
  options = {};
  options.map_path = "/no/such/map.osm.pbf";
  try {
    NavigationDomain bad(options);
    ADD_FAILURE() << "a missing map was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("/no/such/map.osm.pbf"));
  }
}

// The unit scales every feature and nothing else: the same walks, their
// features divided by the unit (the shortest route as the unit gives it
// length 1).
TEST(NavigationDomain, LengthUnitScalesEveryFeatureAndNotThePlans) {
  const NavigationDomain& d = DefaultDomain();
  NavigationDomain::Options options = Defaults();
  options.length_unit_m = d.length_scale_m();
  const NavigationDomain relative(options);
  Eigen::VectorXd theta = d.default_theta();
  theta[2] = d.terrain_set().ThetaOf(TerrainIndex(d, "grass"));
  const auto env = d.MakeEnvironment(theta);
  const auto env_relative = relative.MakeEnvironment(theta);
  EXPECT_NEAR(relative.RouteTrajectory(*env_relative, relative.default_shortest_path()).features[0], 1.0,
              1e-12);
  for (const Eigen::VectorXd& w : {d.user_study_weights(), Eigen::VectorXd(-Eigen::VectorXd::Ones(5))}) {
    const Trajectory a = d.Plan(*env, w), b = relative.Plan(*env_relative, w);
    EXPECT_EQ(a.states, b.states);
    EXPECT_TRUE((a.features * d.length_unit_m()).isApprox(b.features * d.length_scale_m(), 1e-12));
  }
  const Eigen::VectorXd ratio = d.feature_ranges().upper.cwiseQuotient(relative.feature_ranges().upper);
  EXPECT_TRUE(ratio.isApprox(Eigen::VectorXd::Constant(5, d.length_scale_m() / 50.0), 1e-9)) << ratio.transpose();
}

TEST(NavigationDomain, DefaultThetaKeepsEachStretchsDominantTerrain) {
  const NavigationDomain& d = DefaultDomain();
  const Eigen::VectorXd theta = d.default_theta();
  ASSERT_TRUE(d.parameter_space().Contains(theta));
  const auto env = d.MakeEnvironment(theta);
  const auto& terrain = static_cast<const NavigationEnvironment&>(*env).segment_terrain();
  for (size_t k = 0; k < d.theta_stretches().size(); ++k) {
    std::map<int, double> meters;
    for (int s : d.theta_stretches()[k]) meters[d.base_terrain()[s]] += d.graph().segments[s].length_m;
    int dominant = meters.begin()->first;
    for (const auto& [t, m] : meters)
      if (m > meters[dominant]) dominant = t;
    EXPECT_DOUBLE_EQ(theta[k], d.terrain_set().ThetaOf(dominant));
    for (int s : d.theta_stretches()[k]) EXPECT_EQ(terrain[s], dominant);
  }
}

TEST(NavigationDomain, ThetaSetsTheTerrainOfTheShortestPath) {
  const NavigationDomain& d = DefaultDomain();
  const auto& stretches = d.theta_stretches();
  std::set<int> on_path;
  for (const auto& stretch : stretches) on_path.insert(stretch.begin(), stretch.end());
  for (int t = 0; t < d.terrain_set().size(); ++t) {
    const auto env = d.MakeEnvironment(UniformTheta(d, t));
    const Eigen::VectorXd phi = d.RouteTrajectory(*env, d.default_shortest_path()).features;
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(d.feature_dim());
    const double shortest = d.length_scale_m() / d.length_unit_m();  // 2281.1 m in 50 m units
    expected[0] = shortest;
    if (d.terrain_set().types[t].reported) expected[1 + t] = shortest;  // else: length only
    EXPECT_TRUE(phi.isApprox(expected, 1e-12)) << phi.transpose();
    // Off the path, the base terrain stays.
    const auto& terrain = static_cast<const NavigationEnvironment&>(*env).segment_terrain();
    for (size_t s = 0; s < terrain.size(); ++s)
      if (!on_path.count(static_cast<int>(s))) {
        EXPECT_EQ(terrain[s], d.base_terrain()[s]);
      }
  }
  // Changing one coordinate moves exactly that stretch's length to the new terrain.
  Eigen::VectorXd theta = UniformTheta(d, TerrainIndex(d, "paved"));
  theta[4] = d.terrain_set().ThetaOf(TerrainIndex(d, "grass"));
  double stretch_m = 0.0;
  for (int s : stretches[4]) stretch_m += d.graph().segments[s].length_m;
  const Eigen::VectorXd phi = d.RouteTrajectory(*d.MakeEnvironment(theta), d.default_shortest_path()).features;
  EXPECT_NEAR(phi[1 + TerrainIndex(d, "grass")], stretch_m / d.length_unit_m(), 1e-9);
  EXPECT_NEAR(phi[1 + TerrainIndex(d, "paved")], (d.length_scale_m() - stretch_m) / d.length_unit_m(), 1e-9);
}

void ExpectLengthOnlyPlanIsShortestPath(const NavigationDomain& d) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(d.feature_dim());
  w[0] = -1.0;
  const auto env = d.MakeEnvironment(d.default_theta());
  const Trajectory plan = d.Plan(*env, w);
  ExpectValidWalk(d, plan);
  EXPECT_EQ(plan.states, d.RouteTrajectory(*env, d.default_shortest_path()).states);
  EXPECT_NEAR(plan.features[0], d.length_scale_m() / d.length_unit_m(), 1e-9);
}

TEST(NavigationDomain, LengthOnlyRewardFollowsTheShortestPath) {
  ExpectLengthOnlyPlanIsShortestPath(DefaultDomain());
  ExpectLengthOnlyPlanIsShortestPath(NavigationDomain(SmallCity(), Defaults()));
}

// With the whole shortest path made asphalt, a w that strongly penalises
// asphalt takes less asphalt than that path whenever some route does.
void ExpectAsphaltAvoided(const NavigationDomain& d, bool alternative_must_exist) {
  const int asphalt = TerrainIndex(d, "asphalt");
  const auto env = d.MakeEnvironment(UniformTheta(d, asphalt));
  const double shortest_asphalt = d.RouteTrajectory(*env, d.default_shortest_path()).features[1 + asphalt];
  EXPECT_NEAR(shortest_asphalt, d.length_scale_m() / d.length_unit_m(), 1e-9);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(d.feature_dim());
  w[0] = -1.0;
  w[1 + asphalt] = -20.0;
  w.normalize();
  std::vector<double> cost = d.EdgeRewards(*env, w);
  for (double& c : cost) c = -c;
  const Trajectory best = d.RouteTrajectory(*env, ShortestPathEdges(d.graph(), cost, d.start_node(), d.goal_node()));
  const bool alternative = best.features[1 + asphalt] < shortest_asphalt - 1e-9 &&
                           best.features[0] * d.length_unit_m() <= d.max_length_m();
  if (alternative_must_exist) {
    ASSERT_TRUE(alternative);
  }
  const Trajectory plan = d.Plan(*env, w);
  ExpectValidWalk(d, plan);
  if (alternative) {
    EXPECT_LT(plan.features[1 + asphalt], shortest_asphalt - 1e-9);
    EXPECT_GT(plan.features[0], d.length_scale_m() / d.length_unit_m());  // the detour is longer
  }
  // The user study's "avoid asphalt" w agrees.
  const Trajectory study = d.Plan(*env, d.user_study_weights());
  if (alternative) {
    EXPECT_LT(study.features[1 + asphalt], shortest_asphalt);
  }
}

TEST(NavigationDomain, PenalisingAsphaltAvoidsIt) {
  ExpectAsphaltAvoided(DefaultDomain(), /*alternative_must_exist=*/false);
  ExpectAsphaltAvoided(NavigationDomain(SmallCity(), Defaults()), true);
  const std::string path = testing::SharedMap("aguascalientes.osm.pbf");
  CRED_REQUIRE_MAP(path);
  NavigationDomain::Options options;
  options.map_path = path;
  ExpectAsphaltAvoided(NavigationDomain(options), false);
}

// Plan is the best simple route within the bound: brute force over all of
// them on the default map, random θ and random unit w of any sign.
TEST(NavigationDomain, PlansAreTheBestSimpleRoutesWithinTheBound) {
  const NavigationDomain& d = DefaultDomain();
  const StreetGraph& g = d.graph();
  SplitMix64 rng(12);
  int positive = 0;
  for (int i = 0; i < 40; ++i) {
    Eigen::VectorXd theta(d.parameter_space().dim()), w(d.feature_dim());
    for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
    for (int c = 0; c < w.size(); ++c) w[c] = rng.Normal();
    w.normalize();
    const auto env = d.MakeEnvironment(theta);
    const std::vector<double> reward = d.EdgeRewards(*env, w);
    positive += *std::max_element(reward.begin(), reward.end()) > 0.0;
    double best = -std::numeric_limits<double>::infinity();
    std::vector<char> visited(g.num_nodes(), 0);
    std::function<void(int, double, double)> walk = [&](int v, double meters, double value) {
      if (v == d.goal_node()) {
        best = std::max(best, value);
        return;
      }
      for (int e = g.out_offsets[v]; e < g.out_offsets[v + 1]; ++e) {
        const int u = g.edges[e].to;
        const double m = meters + g.segments[g.edges[e].segment].length_m;
        if (visited[u] || m > d.max_length_m() * (1 + 1e-9)) continue;
        visited[u] = 1;
        walk(u, m, value + reward[e]);
        visited[u] = 0;
      }
    };
    visited[d.start_node()] = 1;
    walk(d.start_node(), 0.0, 0.0);
    const Trajectory plan = d.Plan(*env, w);
    ExpectValidWalk(d, plan);
    EXPECT_NEAR(w.dot(plan.features), best, 1e-9 * (1 + std::abs(best))) << "w = " << w.transpose();
  }
  EXPECT_GT(positive, 10);
}

// The bound is max_length_factor × L₀ or L₀ + max_detour_m, whichever is
// shorter, and plans that want length (w rewarding it) reach it.
TEST(NavigationDomain, RoutesAreBoundByTheFactorOrTheDetourWhicheverIsShorter) {
  const NavigationDomain& d = DefaultDomain();
  const double l0 = d.length_scale_m();
  // The default map: 1.2 × 615 m allows 123 m of detour, under the 1000 m cap.
  EXPECT_LT(0.2 * l0, Defaults().max_detour_m);
  EXPECT_NEAR(d.max_length_m(), 1.2 * l0, 1e-9 * l0);
  Eigen::VectorXd longer = Eigen::VectorXd::Zero(d.feature_dim());
  longer[0] = 1.0;  // rewards length alone: the longest route that fits
  for (double detour : {0.0, 50.0, 100.0}) {
    NavigationDomain::Options options;
    options.max_detour_m = detour;
    const NavigationDomain capped(options);
    EXPECT_NEAR(capped.max_length_m(), l0 + detour, 1e-9 * l0) << detour;
    const Trajectory plan = capped.Plan(*capped.MakeEnvironment(capped.default_theta()), longer);
    ExpectValidWalk(capped, plan);
    const double meters = plan.features[0] * capped.length_unit_m();
    if (detour == 0.0) {
      EXPECT_NEAR(meters, l0, 1e-6 * l0);  // only the shortest route fits
    } else {
      // The bound is used: a detour, never beyond it.
      EXPECT_LE(meters, l0 + detour + 1e-6 * l0) << detour;
      EXPECT_GT(meters, l0 + 0.5 * detour) << detour;
    }
  }
  // A 40 × 40-block city: corner to corner its L₀ is about 8 km, so the
  // cap, not 1.2 × L₀, bounds the routes.
  SyntheticCityOptions city;
  city.blocks = 40;
  const NavigationDomain big(MakeSyntheticCity(city), Defaults());
  EXPECT_GT(0.2 * big.length_scale_m(), 1000.0);
  EXPECT_NEAR(big.max_length_m(), big.length_scale_m() + 1000.0, 1e-9 * big.length_scale_m());
}

// The default start and goal are in the 2-core: each has two distinct
// neighbours that are not dead ends, so no route starts or ends on a stub.
TEST(NavigationDomain, DefaultStartAndGoalAvoidDeadEnds) {
  const std::string path = testing::SharedMap("aguascalientes.osm.pbf");
  CRED_REQUIRE_MAP(path);
  NavigationDomain::Options options;
  options.map_path = path;
  const NavigationDomain d(options);
  const StreetGraph& g = d.graph();
  for (int node : {d.start_node(), d.goal_node()}) {
    std::set<int> neighbours;
    for (int e = g.out_offsets[node]; e < g.out_offsets[node + 1]; ++e) neighbours.insert(g.edges[e].to);
    EXPECT_GE(neighbours.size(), 2u) << "node " << g.nodes[node].id;
  }
  // The old default start (farthest from the centre over all intersections)
  // ended a 1.4 km stub; the shortest route no longer begins with one.
  const Trajectory shortest = d.RouteTrajectory(*d.MakeEnvironment(d.default_theta()), d.default_shortest_path());
  for (size_t i = 1; i + 1 < shortest.states.size(); ++i) {
    const int node = g.FindNode(shortest.states[i]);
    std::set<int> neighbours;
    for (int e = g.out_offsets[node]; e < g.out_offsets[node + 1]; ++e) neighbours.insert(g.edges[e].to);
    EXPECT_GE(neighbours.size(), 2u);
  }
}

TEST(NavigationDomain, TrajectoriesAreWalksWhoseTerrainsSumToTheLength) {
  // With every terrain reported (the "full" set) the sum is exact.
  NavigationDomain::Options options = Defaults();
  options.terrain_set = FullTerrainSet();
  const NavigationDomain d(options);
  ASSERT_EQ(d.feature_dim(), 6);
  SplitMix64 rng(4);
  for (int i = 0; i < 20; ++i) {
    Eigen::VectorXd theta(6), w(6);
    for (int k = 0; k < 6; ++k) theta[k] = rng.Uniform();
    for (int c = 0; c < 6; ++c) w[c] = rng.Normal();
    const auto env = d.MakeEnvironment(theta);
    const Trajectory plan = d.Plan(*env, w);
    ExpectValidWalk(d, plan);
    EXPECT_TRUE(plan.reached_goal);
    ExpectValidWalk(d, d.EpsilonGreedyRollout(*env, w, 0.25, i));
    for (const Trajectory& t : d.RandomRollouts(*env, 3, i)) ExpectValidWalk(d, t);
  }
}

TEST(NavigationDomain, RejectsBadThetaWeightsAndEnvironments) {
  const NavigationDomain& d = DefaultDomain();
  const Eigen::VectorXd theta = d.default_theta();
  EXPECT_THROW(d.MakeEnvironment(Eigen::VectorXd::Constant(5, 0.5)), InvalidArgument);
  for (double bad : {std::nan(""), -0.1, 1.1, HUGE_VAL}) {
    Eigen::VectorXd t = theta;
    t[2] = bad;
    EXPECT_THROW(d.MakeEnvironment(t), InvalidArgument) << bad;
  }
  const auto env = d.MakeEnvironment(theta);
  const Eigen::VectorXd w = d.user_study_weights();
  EXPECT_THROW(d.Plan(*env, Eigen::VectorXd::Ones(4)), InvalidArgument);
  for (double bad : {std::nan(""), HUGE_VAL}) {
    Eigen::VectorXd v = w;
    v[1] = bad;
    EXPECT_THROW(d.Plan(*env, v), InvalidArgument);
    EXPECT_THROW(d.EpsilonGreedyRollout(*env, v, 0.25, 1), InvalidArgument);
  }
  for (double bad : {-0.1, 1.5, std::nan("")}) EXPECT_THROW(d.EpsilonGreedyRollout(*env, w, bad, 1), InvalidArgument);
  EXPECT_THROW(d.RandomRollouts(*env, -1, 1), InvalidArgument);
  // An environment of another domain.
  const NavigationDomain city(SmallCity(), Defaults());
  EXPECT_THROW(d.Plan(*city.MakeEnvironment(city.default_theta()), w), InvalidArgument);
  struct Foreign : Environment {
    Eigen::VectorXd t = Eigen::VectorXd::Zero(6);
    const Eigen::VectorXd& theta() const override { return t; }
  };
  EXPECT_THROW(d.Plan(Foreign(), w), InvalidArgument);
  EXPECT_THROW(d.DrawSvg(Foreign(), {}), InvalidArgument);
}

TEST(NavigationDomain, RandomRolloutsAreSeededSimpleRoutes) {
  const NavigationDomain d(SmallCity(), Defaults());
  const auto env = d.MakeEnvironment(d.default_theta());
  const std::vector<Trajectory> a = d.RandomRollouts(*env, 20, 5);
  const std::vector<Trajectory> b = d.RandomRollouts(*env, 20, 5);
  const std::vector<Trajectory> c = d.RandomRollouts(*env, 20, 6);
  ASSERT_EQ(a.size(), 20u);
  EXPECT_TRUE(d.RandomRollouts(*env, 0, 5).empty());
  std::set<std::vector<int64_t>> distinct;
  int differ = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ExpectValidWalk(d, a[i]);
    EXPECT_EQ(a[i].states, b[i].states);
    differ += a[i].states != c[i].states;
    distinct.insert(a[i].states);
  }
  EXPECT_GT(differ, 10);
  EXPECT_GT(distinct.size(), 15u);
  // Rollout k does not depend on how many were asked for.
  EXPECT_EQ(d.RandomRollouts(*env, 3, 5)[2].states, a[2].states);
}

TEST(NavigationDomain, EpsilonGreedyRollouts) {
  const NavigationDomain d(SmallCity(), Defaults());
  const auto env = d.MakeEnvironment(d.default_theta());
  const Eigen::VectorXd w = d.user_study_weights();
  EXPECT_EQ(d.EpsilonGreedyRollout(*env, w, 0.0, 3).states, d.Plan(*env, w).states);
  EXPECT_EQ(d.EpsilonGreedyRollout(*env, w, 0.25, 3).states, d.EpsilonGreedyRollout(*env, w, 0.25, 3).states);
  int differ = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const Trajectory t = d.EpsilonGreedyRollout(*env, w, 0.25, seed);
    ExpectValidWalk(d, t);
    differ += t.states != d.Plan(*env, w).states;
  }
  EXPECT_GT(differ, 10);
  // Every rollout, also with only random steps, is a simple route to the goal.
  for (uint64_t seed = 0; seed < 5; ++seed) ExpectValidWalk(d, d.EpsilonGreedyRollout(*env, w, 1.0, seed));
}

// Rollouts start from a memo of each (θ, w)'s plan: a domain that has planned
// other (θ, w) before gives the rollouts of a domain that never planned.
TEST(NavigationDomain, EpsilonGreedyRolloutsAreTheSameWithTheirPlansKept) {
  const NavigationDomain warm(SmallCity(), Defaults());
  const Eigen::VectorXd w = warm.user_study_weights();
  const std::vector<Eigen::VectorXd> thetas = {Eigen::VectorXd::Zero(warm.default_theta().size()),
                                               Eigen::VectorXd::Ones(warm.default_theta().size())};
  const std::vector<Eigen::VectorXd> weights = {w, -w};
  // The memo's key must hold θ and w: each of them alone changes the plan.
  EXPECT_NE(warm.Plan(*warm.MakeEnvironment(thetas[0]), w).states,
            warm.Plan(*warm.MakeEnvironment(thetas[1]), w).states);
  EXPECT_NE(warm.Plan(*warm.MakeEnvironment(thetas[0]), w).states,
            warm.Plan(*warm.MakeEnvironment(thetas[0]), -w).states);
  for (int pass = 0; pass < 2; ++pass) {
    for (const Eigen::VectorXd& theta : thetas) {
      for (const Eigen::VectorXd& v : weights) {
        for (uint64_t seed = 0; seed < 3; ++seed) {
          const NavigationDomain cold(SmallCity(), Defaults());
          EXPECT_EQ(warm.EpsilonGreedyRollout(*warm.MakeEnvironment(theta), v, 0.25, seed).states,
                    cold.EpsilonGreedyRollout(*cold.MakeEnvironment(theta), v, 0.25, seed).states)
              << "pass " << pass << ", θ " << theta.transpose() << ", w " << v.transpose() << ", seed " << seed;
        }
      }
    }
  }
}

TEST(NavigationDomain, FeatureRangesCoverSampledTrajectories) {
  const NavigationDomain d(Defaults());
  std::vector<FeatureRanges> concurrent(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) threads.emplace_back([&, i] { concurrent[i] = d.feature_ranges(); });
  for (std::thread& t : threads) t.join();
  const FeatureRanges r = d.feature_ranges();
  ASSERT_EQ(r.lower.size(), d.feature_dim());
  ASSERT_EQ(r.upper.size(), d.feature_dim());
  for (const FeatureRanges& c : concurrent) {
    EXPECT_EQ(c.lower, r.lower);
    EXPECT_EQ(c.upper, r.upper);
  }
  EXPECT_TRUE((r.lower.array() < r.upper.array()).all());
  EXPECT_GE(r.lower.minCoeff(), 0.0);
  // Goal-reaching plans are at least as long as the shortest path; rollouts may be shorter.
  EXPECT_GE(r.upper[0], 1.0);
  // Random θ put every terrain on the route at some point.
  EXPECT_GT(r.upper.tail(4).minCoeff(), 0.1);
  // Reproducible from the seed.
  const FeatureRanges again = NavigationDomain(Defaults()).feature_ranges();
  EXPECT_EQ(again.upper, r.upper);

  NavigationDomain::Options none;
  none.range_weights = none.range_rollouts = 0;
  const FeatureRanges empty = NavigationDomain(none).feature_ranges();
  EXPECT_EQ(empty.lower, Eigen::VectorXd::Zero(5));
  EXPECT_EQ(empty.upper, Eigen::VectorXd::Ones(5));
}

TEST(NavigationDomain, UserStudyWeights) {
  const Eigen::VectorXd w = NavigationDomain::UserStudyWeights(DefaultTerrainSet());
  Eigen::VectorXd expected(5);
  expected << -1.0, -0.1, -2.0, -5.0, -0.1;
  EXPECT_TRUE(w.isApprox(expected.normalized(), 1e-15));
  EXPECT_EQ(DefaultDomain().user_study_weights(), w);
  const Eigen::VectorXd full = NavigationDomain::UserStudyWeights(FullTerrainSet());
  ASSERT_EQ(full.size(), 6);
  EXPECT_DOUBLE_EQ(full[5], full[1]);  // brick as paved
  TerrainSet custom = DefaultTerrainSet();
  custom.types[1].name = "sand";
  EXPECT_THROW(NavigationDomain::UserStudyWeights(custom), InvalidArgument);
  NavigationDomain::Options options;
  options.terrain_set = custom;
  EXPECT_EQ(NavigationDomain(options).user_study_weights().size(), 0);
}

// Minimal SVG structure from a real XML parse: element names, the ids of the
// enclosing groups, and the text.
struct SvgSummary {
  bool well_formed = false;
  std::string root;
  std::map<std::string, int> polylines_in;  // group id → polylines inside
  std::string text;
};

SvgSummary ParseSvg(const std::string& svg) {
  struct State {
    SvgSummary summary;
    std::vector<std::string> groups;
    int depth = 0;
  } state;
  XML_Parser parser = XML_ParserCreate("UTF-8");
  XML_SetUserData(parser, &state);
  XML_SetElementHandler(
      parser,
      [](void* data, const XML_Char* name, const XML_Char** attributes) {
        State& s = *static_cast<State*>(data);
        if (s.depth++ == 0) s.summary.root = name;
        std::string id;
        for (int i = 0; attributes[i]; i += 2)
          if (std::string(attributes[i]) == "id") id = attributes[i + 1];
        if (std::string(name) == "g") s.groups.push_back(id);
        if (std::string(name) == "polyline" && !s.groups.empty()) ++s.summary.polylines_in[s.groups.back()];
      },
      [](void* data, const XML_Char* name) {
        State& s = *static_cast<State*>(data);
        --s.depth;
        if (std::string(name) == "g") s.groups.pop_back();
      });
  XML_SetCharacterDataHandler(parser, [](void* data, const XML_Char* text, int length) {
    static_cast<State*>(data)->summary.text.append(text, length);
  });
  state.summary.well_formed = XML_Parse(parser, svg.data(), static_cast<int>(svg.size()), 1) == XML_STATUS_OK;
  XML_ParserFree(parser);
  return state.summary;
}

TEST(NavigationDomain, DrawsBothTrajectoriesWithTheCredit) {
  const NavigationDomain& d = DefaultDomain();
  const auto env = d.MakeEnvironment(UniformTheta(d, TerrainIndex(d, "asphalt")));
  const Trajectory a = d.Plan(*env, d.user_study_weights());
  Eigen::VectorXd length_only = Eigen::VectorXd::Zero(5);
  length_only[0] = -1.0;
  const Trajectory b = d.Plan(*env, length_only);
  const SvgSummary svg = ParseSvg(d.DrawSvg(*env, {&a, &b}));
  ASSERT_TRUE(svg.well_formed);
  EXPECT_EQ(svg.root, "svg");
  EXPECT_EQ(svg.polylines_in.at("streets"), static_cast<int>(d.graph().segments.size()));
  EXPECT_EQ(svg.polylines_in.at("trajectory-A"), 1);
  EXPECT_EQ(svg.polylines_in.at("trajectory-B"), 1);
  EXPECT_THAT(svg.text, HasSubstr("© OpenStreetMap contributors"));
  EXPECT_THAT(svg.text, HasSubstr("trajectory A"));
  EXPECT_THAT(svg.text, HasSubstr("trajectory B"));
  for (const char* terrain : {"paved", "grass", "asphalt", "concrete"})
    EXPECT_THAT(svg.text, HasSubstr(terrain));
  EXPECT_THAT(svg.text, HasSubstr("start"));
  EXPECT_THAT(svg.text, HasSubstr("goal"));

  const SvgSummary one = ParseSvg(d.DrawSvg(*env, {&a}));
  ASSERT_TRUE(one.well_formed);
  EXPECT_EQ(one.polylines_in.count("trajectory-B"), 0u);
  EXPECT_THROW(d.DrawSvg(*env, {&a, &b, &a}), InvalidArgument);
  // A null slot is left out: B alone is drawn as B (the web page's B panel).
  const SvgSummary only_b = ParseSvg(d.DrawSvg(*env, {nullptr, &b}));
  ASSERT_TRUE(only_b.well_formed);
  EXPECT_EQ(only_b.polylines_in.count("trajectory-A"), 0u);
  EXPECT_GT(only_b.polylines_in.count("trajectory-B"), 0u);
  EXPECT_THAT(only_b.text, Not(HasSubstr("trajectory A")));

  // A scale bar; a route that drives a street twice is marked "×2" there.
  EXPECT_THAT(d.DrawSvg(*env, {&a}), HasSubstr("<g id=\"scale-bar\""));
  MapPicture picture;
  picture.streets.push_back({{Eigen::Vector2d(0, 0), Eigen::Vector2d(300, 0)}, "#888888"});
  Trajectory back_and_forth;
  back_and_forth.path = {Eigen::Vector2d(0, 0), Eigen::Vector2d(100, 0), Eigen::Vector2d(0, 0),
                         Eigen::Vector2d(100, 0), Eigen::Vector2d(300, 0)};
  Trajectory straight;
  straight.path = {Eigen::Vector2d(0, 0), Eigen::Vector2d(300, 0)};
  picture.trajectories = {&back_and_forth, &straight};
  picture.goal = Eigen::Vector2d(300, 0);
  const std::string repeats = RenderMapSvg(picture);
  EXPECT_THAT(repeats, HasSubstr("id=\"scale-bar\""));
  EXPECT_THAT(repeats, HasSubstr(">\u00d73</text>"));  // 0-100 m driven three times
  EXPECT_EQ(repeats.find(">\u00d72</text>"), std::string::npos);

  // A synthetic city is not OSM data: no credit.
  const NavigationDomain city(SmallCity(), Defaults());
  const auto city_env = city.MakeEnvironment(city.default_theta());
  const Trajectory c = city.Plan(*city_env, city.user_study_weights());
  const SvgSummary drawn = ParseSvg(city.DrawSvg(*city_env, {&c}));
  ASSERT_TRUE(drawn.well_formed);
  EXPECT_THAT(drawn.text, ::testing::Not(HasSubstr("OpenStreetMap")));
}

}  // namespace
}  // namespace cred
