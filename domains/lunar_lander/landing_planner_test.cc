#include "domains/lunar_lander/landing_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common/check.h"
#include "common/seed.h"

namespace cred {
namespace {

LunarLanderSimulator::Options World(uint64_t seed, double wind) {
  LunarLanderSimulator::Options o;
  o.seed = seed;
  o.wind_power = wind;
  return o;
}

TEST(LandingPlanner, LandsOnThePadInAtLeastNinetyPercentOfSeededCasesAcrossWindPowers) {
  const LandingPlanner planner(LandingPlanner::Options{});
  int landed = 0, cases = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    for (double wind : {1.0, 5.0, 10.0, 15.0, 20.0}) {
      // A different preference per case, any signs.
      const double a = 6.283185307179586 * static_cast<double>(DeriveSeed(seed, static_cast<uint64_t>(wind)) >> 11) * 0x1.0p-53;
      const LandingPlanner::Summary s = planner.Plan(World(seed, wind), {std::cos(a), std::sin(a)});
      ++cases;
      landed += s.rollout.landed;
      if (!s.rollout.landed) std::printf(  // which cases fail, to tune the controller
          "seed %lu wind %.0f: %s score %.2f it %d replays %d p %.2f %.2f %.2f %.2f\n", static_cast<unsigned long>(seed), wind, s.rollout.note.c_str(), s.score, s.iterations, s.replays, s.params.offset, s.params.turn_height, s.params.descent_speed, s.params.descent_gain);
    }
  }
  EXPECT_GE(landed, 0.9 * cases) << landed << " of " << cases;
}

TEST(LandingPlanner, OppositeHorizontalWeightsApproachFromOppositeSides) {
  const LandingPlanner planner(LandingPlanner::Options{});
  for (double wind : {3.0, 15.0}) {
    const LandingPlanner::Summary right = planner.Plan(World(2, wind), {0.0, 1.0});
    const LandingPlanner::Summary left = planner.Plan(World(2, wind), {0.0, -1.0});
    ASSERT_TRUE(right.rollout.landed) << right.rollout.note;
    ASSERT_TRUE(left.rollout.landed) << left.rollout.note;
    EXPECT_GT(right.rollout.features[1], 0.2);
    EXPECT_LT(left.rollout.features[1], -0.2);
  }
}

TEST(LandingPlanner, TradesDescentSpeedAsAsked) {
  const LandingPlanner planner(LandingPlanner::Options{});
  const LandingPlanner::Summary fast = planner.Plan(World(4, 8.0), {1.0, 0.0});
  const LandingPlanner::Summary slow = planner.Plan(World(4, 8.0), {-1.0, 0.0});
  ASSERT_TRUE(fast.rollout.landed && slow.rollout.landed) << fast.rollout.note << slow.rollout.note;
  EXPECT_GT(fast.rollout.features[0], slow.rollout.features[0] + 0.2);
}

TEST(LandingPlanner, IsAPureFunctionOfWorldAndWeights) {
  const LandingPlanner planner(LandingPlanner::Options{});
  const LandingPlanner::Summary a = planner.Plan(World(6, 12.0), {0.6, -0.8});
  const LandingPlanner::Summary b = planner.Plan(World(6, 12.0), {0.6, -0.8});
  EXPECT_EQ(a.rollout.features, b.rollout.features);
  EXPECT_EQ(a.rollout.path, b.rollout.path);
  // The returned trajectory is the full-fidelity replay of its parameters.
  const LanderRollout replay = FlyController(World(6, 12.0), a.params);
  EXPECT_EQ(replay.features, a.rollout.features);
}

TEST(LandingPlanner, RejectsBadOptionsAndWeights) {
  LandingPlanner::Options o;
  o.elites = 17;
  EXPECT_THROW(LandingPlanner{o}, InvalidArgument);
  o = {};
  o.iterations = 0;
  EXPECT_THROW(LandingPlanner{o}, InvalidArgument);
  const LandingPlanner planner(LandingPlanner::Options{});
  EXPECT_THROW(planner.Plan(World(0, 5.0), {std::nan(""), 0.0}), InvalidArgument);
}

}  // namespace
}  // namespace cred
