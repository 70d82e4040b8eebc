#include "domains/lunar_lander/landing_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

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
          "seed %lu wind %.0f: %s score %.2f it %d replays %d p %.2f %.2f %.2f\n", static_cast<unsigned long>(seed), wind,
          s.rollout.note.c_str(), s.score, s.iterations, s.replays, s.params.descent_speed, s.params.offset,
          s.params.touchdown_offset);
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

// The plans for w around the unit circle move with w's direction: no two
// neighbours alike, at most one jump across the envelope, most aimed where their w
// points on it, and most scoring under their own w at least as well as the
// other plans do (within a small tolerance) — what makes counterfactual
// queries for different w informative. The planner these replaced, under
// a pure wᵀΦ objective, gave three kinds of landing: neighbours with equal
// features. Where the envelope's edge is out of reach (fast with a far
// offset, or in gusts) plans bunch on the reachable edge, hence "most".
TEST(LandingPlanner, PlansMoveContinuouslyWithTheDirectionOfW) {
  const LandingPlanner planner(LandingPlanner::Options{});
  const LandingPlanner::Options& o = planner.options();
  constexpr int kDirections = 12;
  for (double wind : {2.0, 8.0}) {
    std::vector<Eigen::Vector2d> w, phi;
    for (int i = 0; i < kDirections; ++i) {
      const double a = 6.283185307179586 * i / kDirections;
      w.emplace_back(std::cos(a), std::sin(a));
      // The domain's default world (seed 0).
      const LandingPlanner::Summary s = planner.Plan(World(0, wind), w.back());
      EXPECT_TRUE(s.rollout.landed) << "wind " << wind << " direction " << i << ": " << s.rollout.note;
      phi.push_back(s.rollout.features);
    }
    int aimed = 0, optimal_pairs = 0, jumps = 0;
    for (int i = 0; i < kDirections; ++i) {
      const Eigen::Vector2d& next = phi[(i + 1) % kDirections];
      // Neighbours 30° apart: distinct, and at most one jump across the
      // envelope (its circumference is about 5.4, so a step is about 0.45).
      EXPECT_GT((next - phi[i]).norm(), 0.02) << "wind " << wind << " directions " << i << ", " << i + 1;
      jumps += (next - phi[i]).norm() > 1.2;
      // Aimed: the plan's direction from the envelope's centre is within
      // 45° of its target's.
      const Eigen::Vector2d z = (phi[i] - o.envelope_centre).cwiseQuotient(o.envelope_radii);
      const Eigen::Vector2d target = (EnvelopeTarget(o, w[i]) - o.envelope_centre).cwiseQuotient(o.envelope_radii);
      aimed += z.normalized().dot(target) > std::cos(0.785);
      for (int j = 0; j < kDirections; ++j) optimal_pairs += w[i].dot(phi[i]) >= w[i].dot(phi[j]) - 0.06;
    }
    EXPECT_LE(jumps, 1) << "wind " << wind;
    EXPECT_GE(aimed, 0.75 * kDirections) << "wind " << wind;
    EXPECT_GE(optimal_pairs, 0.85 * kDirections * kDirections) << "wind " << wind;
  }
}

TEST(LandingPlanner, EnvelopeTargetMaximisesWOverTheEllipse) {
  const LandingPlanner::Options o;
  for (int i = 0; i < 16; ++i) {
    const double a = 6.283185307179586 * i / 16;
    const Eigen::Vector2d w(std::cos(a), std::sin(a));
    const Eigen::Vector2d best = EnvelopeTarget(o, w);
    EXPECT_NEAR(((best - o.envelope_centre).cwiseQuotient(o.envelope_radii)).norm(), 1.0, 1e-12);
    for (int j = 0; j < 64; ++j) {
      const double b = 6.283185307179586 * j / 64;
      const Eigen::Vector2d other = o.envelope_centre + o.envelope_radii.cwiseProduct(Eigen::Vector2d(std::cos(b), std::sin(b)));
      EXPECT_GE(w.dot(best), w.dot(other) - 1e-12);
    }
  }
  EXPECT_EQ(EnvelopeTarget(o, Eigen::Vector2d::Zero()), o.envelope_centre);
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
  o = {};
  o.envelope_radii = {0.3, 0.0};
  EXPECT_THROW(LandingPlanner{o}, InvalidArgument);
  EXPECT_THROW(planner.Plan(World(0, 5.0), {std::nan(""), 0.0}), InvalidArgument);
}

}  // namespace
}  // namespace cred
