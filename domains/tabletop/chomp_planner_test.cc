#include "domains/tabletop/chomp_planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/check.h"

namespace cred {
namespace {

constexpr int kGroup[kTabletopObjects] = {0, 2, 2, 1, 1, 2, 1};  // fruit, accessories, electronics

ChompReward GroupReward(double fruit, double accessories, double electronics, double length) {
  const double w[3] = {fruit, accessories, electronics};
  ChompReward r;
  for (int o = 0; o < kTabletopObjects; ++o) r.object_weights[o] = w[kGroup[o]];
  r.length_weight = length;
  return r;
}

double Electronics(const TabletopMeasurement& m) {
  double e = 0.0;
  for (int o = 0; o < kTabletopObjects; ++o)
    if (kGroup[o] == 2) e += m.over[o];
  return e;
}

TEST(ChompPlanner, PlansReachTheGoalWithinJointLimitsWithoutCollisions) {
  const ChompPlanner planner(ChompPlanner::Options{});
  const Eigen::Vector3d lo = TabletopScene::JointLower(), hi = TabletopScene::JointUpper();
  for (uint64_t seed : {11u, 12u, 13u}) {
    const TabletopScene scene(RandomLayout(seed));
    for (const ChompReward& reward : {GroupReward(0, 0, 0, -1), GroupReward(-0.05, -0.05, -0.9, -0.45),
                                      GroupReward(0.5, 0.5, 0.5, 0.5)}) {
      const ChompPlanner::Summary s = planner.Plan(scene, reward);
      const Eigen::MatrixXd& xi = s.trajectory;
      ASSERT_EQ(xi.rows(), planner.options().waypoints);
      EXPECT_EQ(Eigen::Vector3d(xi.row(0).transpose()), scene.start_q());
      EXPECT_EQ(Eigen::Vector3d(xi.row(xi.rows() - 1).transpose()), scene.goal_q());
      EXPECT_LT((s.measurement.cup.back() - TabletopScene::GoalCup()).norm(), 1e-9);
      for (int j = 0; j < xi.rows(); ++j)
        for (int c = 0; c < 3; ++c) {
          EXPECT_GE(xi(j, c), lo[c]);
          EXPECT_LE(xi(j, c), hi[c]);
        }
      EXPECT_TRUE(s.collision_free) << s.collision << " in " << LayoutToString(scene.layout());
      // Finer than the planner's own check: 8 states between waypoints.
      EXPECT_EQ(FirstCollision(scene, xi, 8), "") << LayoutToString(scene.layout());
      // Smooth: no joint jumps between neighbouring waypoints.
      for (int j = 0; j + 1 < xi.rows(); ++j) EXPECT_LT((xi.row(j + 1) - xi.row(j)).norm(), 0.3);
      EXPECT_NEAR(s.reward, RewardOf(reward, MeasureTrajectory(scene, xi)), 1e-12);
    }
  }
}

// Plan checks contacts only of trajectories that can still be chosen; it
// must choose what checking every one of them chooses (collision-free first,
// then the true reward, then CHOMP's cost). Few obstacle weight and many
// detours make some of them collide.
TEST(ChompPlanner, CheckingOnlyTrajectoriesThatCanBeChosenChoosesAsCheckingAll) {
  for (const double obstacle_weight : {4.0, 0.05}) {
    ChompPlanner::Options options;
    options.obstacle_weight = obstacle_weight;
    const ChompPlanner planner(options);
    int colliding = 0, cases = 0;
    for (uint64_t seed : {21u, 22u, 23u, 24u}) {
      const TabletopScene scene(RandomLayout(seed));
      for (const ChompReward& reward : {GroupReward(0, 0, 0, -1), GroupReward(0.9, 0.2, -0.3, 0.1),
                                        GroupReward(0.5, 0.5, 0.5, 0.5), GroupReward(1, 1, 1, 0)}) {
        ChompPlanner::Summary expected;
        for (size_t k = 0; k < options.detours.size(); ++k) {
          ChompPlanner::Summary s =
              planner.Optimize(scene, reward, planner.InitialTrajectory(scene, options.detours[k]), options.iterations);
          colliding += s.collision_free ? 0 : 1;
          const bool better = expected.initial_trajectory < 0 || (s.collision_free && !expected.collision_free) ||
                              (s.collision_free == expected.collision_free &&
                               (s.reward > expected.reward + 1e-12 ||
                                (s.reward > expected.reward - 1e-12 && s.final_cost < expected.final_cost)));
          s.initial_trajectory = static_cast<int>(k);
          if (better) expected = s;
        }
        const ChompPlanner::Summary planned = planner.Plan(scene, reward);
        ++cases;
        EXPECT_EQ(planned.initial_trajectory, expected.initial_trajectory) << "layout " << seed;
        EXPECT_EQ(planned.trajectory, expected.trajectory) << "layout " << seed;
        EXPECT_EQ(planned.collision_free, expected.collision_free) << "layout " << seed;
        EXPECT_EQ(planned.collision, expected.collision) << "layout " << seed;
        EXPECT_EQ(planned.reward, expected.reward) << "layout " << seed;
      }
    }
    if (obstacle_weight < 1.0) {
      EXPECT_GT(colliding, 0) << "no colliding trajectory among " << 5 * cases;
    }
  }
}

TEST(ChompPlanner, PenalisingElectronicsPassesOverFewerElectronicsThanTheNeutralPlan) {
  const ChompPlanner planner(ChompPlanner::Options{});
  double neutral = 0.0, averse = 0.0;
  int strictly_fewer = 0, more = 0;
  for (uint64_t seed = 20; seed < 28; ++seed) {
    const TabletopScene scene(RandomLayout(seed));
    const double n = Electronics(planner.Plan(scene, GroupReward(0, 0, 0, -1)).measurement);
    const double a = Electronics(planner.Plan(scene, GroupReward(0, 0, -2, -1)).measurement);
    neutral += n;
    averse += a;
    strictly_fewer += a < n;
    more += a > n;
  }
  EXPECT_LT(averse, 0.5 * neutral) << "neutral " << neutral << ", averse " << averse;
  EXPECT_GT(strictly_fewer, 0);
  EXPECT_EQ(more, 0);
}

// The hover fractions count the waypoints whose cup is over each object's
// footprint (computed from the primitives), one waypoint at a time.
TEST(ChompPlanner, HoverFractionsCountWaypointsOverEachFootprint) {
  const ChompPlanner planner(ChompPlanner::Options{});
  int over = 0;
  for (uint64_t seed : {51u, 52u, 53u}) {
    const TabletopScene scene(RandomLayout(seed));
    const ChompPlanner::Summary s = planner.Plan(scene, GroupReward(0, 0, 0, -1));
    const int n = static_cast<int>(s.trajectory.rows());
    for (int o = 0; o < kTabletopObjects; ++o) {
      int count = 0;
      for (const Eigen::Vector3d& cup : s.measurement.cup) count += scene.objects()[o].FootprintContains(cup.head<2>());
      EXPECT_EQ(count, std::lround(s.measurement.over[o] * n)) << TabletopObjectNames()[o];
      over += count;
    }
  }
  EXPECT_GT(over, 0);  // the neutral plans do pass over objects
}

TEST(ChompPlanner, OppositeWeightsGiveDifferentFeatures) {
  const ChompPlanner planner(ChompPlanner::Options{});
  const TabletopScene scene(RandomLayout(31));
  const ChompPlanner::Summary seek = planner.Plan(scene, GroupReward(1, 1, 1, 0));
  const ChompPlanner::Summary avoid = planner.Plan(scene, GroupReward(-1, -1, -1, 0));
  EXPECT_GT(seek.measurement.over.sum(), avoid.measurement.over.sum() + 0.1);
}

TEST(ChompPlanner, OptimizationLowersTheCostAndIsReproducible) {
  const ChompPlanner planner(ChompPlanner::Options{});
  const TabletopScene scene(RandomLayout(41));
  const ChompReward reward = GroupReward(-0.1, -0.1, -2, -1);
  const ChompPlanner::Summary s = planner.Optimize(scene, reward, planner.InitialTrajectory(scene, 0.0), 30);
  EXPECT_LT(s.final_cost, s.initial_cost);
  const ChompPlanner::Summary again = planner.Optimize(scene, reward, planner.InitialTrajectory(scene, 0.0), 30);
  EXPECT_EQ(s.trajectory, again.trajectory);
  EXPECT_EQ(planner.Plan(scene, reward).trajectory, planner.Plan(scene, reward).trajectory);
}

TEST(ChompPlanner, SmoothNoiseIsSeededAndZeroAtTheEndpoints) {
  const ChompPlanner planner(ChompPlanner::Options{});
  const Eigen::MatrixXd a = planner.SmoothNoise(5, Eigen::Vector3d(0.3, 0.3, 0.1));
  EXPECT_EQ(a, planner.SmoothNoise(5, Eigen::Vector3d(0.3, 0.3, 0.1)));
  EXPECT_NE(a, planner.SmoothNoise(6, Eigen::Vector3d(0.3, 0.3, 0.1)));
  EXPECT_EQ(a.row(0).norm(), 0.0);
  EXPECT_EQ(a.row(a.rows() - 1).norm(), 0.0);
  // Smooth: neighbouring waypoints move together far more than the noise's size.
  double step = 0.0;
  for (int j = 1; j + 1 < a.rows(); ++j) step = std::max(step, (a.row(j + 1) - a.row(j)).cwiseAbs().maxCoeff());
  EXPECT_LT(step, 0.5 * a.cwiseAbs().maxCoeff());
}

TEST(ChompPlanner, RejectsBadOptionsAndInputs) {
  ChompPlanner::Options o;
  o.waypoints = 2;
  EXPECT_THROW(ChompPlanner{o}, InvalidArgument);
  o = {};
  o.eta = 0.0;
  EXPECT_THROW(ChompPlanner{o}, InvalidArgument);
  o = {};
  o.detours.clear();
  EXPECT_THROW(ChompPlanner{o}, InvalidArgument);
  const ChompPlanner planner(ChompPlanner::Options{});
  const TabletopScene scene(RandomLayout(1));
  ChompReward bad = GroupReward(0, 0, 0, 0);
  bad.object_weights[2] = std::nan("");
  EXPECT_THROW(planner.Plan(scene, bad), InvalidArgument);
  EXPECT_THROW(planner.Optimize(scene, GroupReward(0, 0, 0, 0), Eigen::MatrixXd::Zero(5, 3), 3), InvalidArgument);
}

}  // namespace
}  // namespace cred
