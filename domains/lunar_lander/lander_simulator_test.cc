#include "domains/lunar_lander/lander_simulator.h"

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "common/check.h"

namespace cred {
namespace {

using C = LanderConstants;

LunarLanderSimulator::Options Calm(uint64_t seed = 3) {
  LunarLanderSimulator::Options o;
  o.seed = seed;
  return o;
}

TEST(LanderTerrain, HasAFlatHelipadInTheMiddleAtAQuarterHeight) {
  for (uint64_t seed : {0u, 1u, 2u}) {
    const LanderTerrain t = MakeLanderTerrain(seed);
    EXPECT_DOUBLE_EQ(t.helipad_x1, 8.0);
    EXPECT_DOUBLE_EQ(t.helipad_x2, 12.0);
    for (int i = 4; i <= 6; ++i) EXPECT_NEAR(t.y[i], 0.99 * C::kHelipadY, 1e-12);
    for (int i = 0; i < C::kChunks; ++i) {
      EXPECT_GE(t.y[i], 0.0);
      EXPECT_LE(t.y[i], 0.99 * C::kHeight / 2);
    }
  }
  EXPECT_NE(MakeLanderTerrain(0).y[0], MakeLanderTerrain(1).y[0]);
}

// libbox2d's own step timers are replaced by the no-op ones of
// lander_simulator.cc (a fifth of a plan's time): a world of 300 colliding
// boxes, whose steps Box2D's gettimeofday timers would measure at well over a
// microsecond, reports a profile of zero.
TEST(LunarLanderSimulator, Box2DStepTimersAreSwitchedOff) {
  b2World world(b2Vec2(0.0f, -10.0f));
  b2BodyDef ground_def;
  b2Body* ground = world.CreateBody(&ground_def);
  b2PolygonShape floor;
  floor.SetAsBox(50.0f, 1.0f);
  ground->CreateFixture(&floor, 0.0f);
  b2PolygonShape box;
  box.SetAsBox(0.5f, 0.5f);
  for (int i = 0; i < 300; ++i) {
    b2BodyDef def;
    def.type = b2_dynamicBody;
    def.position.Set(static_cast<float>(i % 20) - 10.0f, 2.0f + static_cast<float>(i / 20));
    world.CreateBody(&def)->CreateFixture(&box, 1.0f);
  }
  float measured_ms = 0.0f;
  for (int step = 0; step < 60; ++step) {
    world.Step(1.0f / 50.0f, 8, 3);
    measured_ms += world.GetProfile().step + world.GetProfile().solve;
  }
  EXPECT_EQ(measured_ms, 0.0f) << "libbox2d's own b2Timer is timing the steps again";
}

TEST(LunarLanderSimulator, FreeFallAcceleratesAtGravity) {
  LunarLanderSimulator sim(Calm());
  // The spring legs jiggle the body step by step, so compare over 20 steps.
  const Eigen::Vector2d v0 = sim.velocity();
  for (int k = 0; k < 20; ++k) sim.Step(LanderDiscreteAction::kNoop);
  ASSERT_FALSE(sim.leg_contact(0) || sim.leg_contact(1));
  EXPECT_NEAR((sim.velocity().y() - v0.y()) / 20, C::kGravity / C::kFps, 0.002);
  EXPECT_NEAR(sim.velocity().x() - v0.x(), 0.0, 0.02);
}

TEST(LunarLanderSimulator, MainEngineDecelerates) {
  LunarLanderSimulator sim(Calm());
  const double vy = sim.velocity().y();
  for (int k = 0; k < 10; ++k) sim.Step(LanderDiscreteAction::kMainEngine);
  // Thrust (about 1.7 N·s per step on ~5 kg, dispersed) beats gravity's 0.2 m/s per step.
  EXPECT_GT((sim.velocity().y() - vy) / 10, 0.1);
  EXPECT_LT(std::abs(sim.angle()), 0.2);
}

TEST(LunarLanderSimulator, SideEnginesTurnTheLanderOppositeWays) {
  LunarLanderSimulator left(Calm()), right(Calm());
  for (int k = 0; k < 10; ++k) {
    left.Step(LanderDiscreteAction::kLeftEngine);
    right.Step(LanderDiscreteAction::kRightEngine);
  }
  EXPECT_GT(left.angular_velocity(), 0.05);
  EXPECT_LT(right.angular_velocity(), -0.05);
}

TEST(LunarLanderSimulator, WindPushesSidewaysOnlyWhileAirborne) {
  LunarLanderSimulator::Options windy = Calm();
  windy.wind_power = 20.0;
  LunarLanderSimulator calm(Calm()), blown(windy);
  bool airborne_gust = false;
  while (!blown.done() && !(blown.leg_contact(0) || blown.leg_contact(1))) {
    const double dvx_calm = calm.velocity().x(), dvx_blown = blown.velocity().x();
    calm.Step(LanderDiscreteAction::kNoop);
    blown.Step(LanderDiscreteAction::kNoop);
    if (blown.leg_contact(0) || blown.leg_contact(1)) break;
    // F = m a over one step; the legs hang on joints, so allow them some slack.
    const double expected = blown.last_wind_force() / (blown.mass() * C::kFps);
    EXPECT_NEAR((blown.velocity().x() - dvx_blown) - (calm.velocity().x() - dvx_calm), expected,
                0.05 * std::abs(expected) + 1e-4);
    airborne_gust |= std::abs(blown.last_wind_force()) > 1.0;
  }
  EXPECT_TRUE(airborne_gust);
  // Once a leg is down, no more wind.
  while (!blown.done() && (blown.leg_contact(0) || blown.leg_contact(1))) {
    blown.Step(LanderDiscreteAction::kNoop);
    if (blown.leg_contact(0) || blown.leg_contact(1)) {
      EXPECT_EQ(blown.last_wind_force(), 0.0);
    }
  }
}

// Hovers down slowly onto the pad: tilt to hold over the pad centre, throttle
// for a descent rate that slows near the ground, engines off once both legs
// are down.
void SoftLanding(LunarLanderSimulator& sim) {
  while (!sim.done()) {
    const double dx = sim.position().x() - sim.terrain().pad_centre();
    const double height = sim.position().y() - C::kTouchdownY;
    const bool down = sim.leg_contact(0) && sim.leg_contact(1);
    const double angle_ref = std::clamp(0.15 * dx + 0.3 * sim.velocity().x(), -0.4, 0.4);
    LanderAction a;
    a.main = down ? -1.0 : 4.0 * (-0.5 - 0.3 * height - sim.velocity().y());
    a.lateral = down ? 0.0
                     : std::clamp(-10.0 * (angle_ref - sim.angle()) + 4.0 * sim.angular_velocity(), -1.0, 1.0);
    sim.Step(a);
  }
}

TEST(LunarLanderSimulator, DetectsLegContactAndComesToRest) {
  LunarLanderSimulator::Options o = Calm(5);
  LunarLanderSimulator sim(o);
  SoftLanding(sim);
  EXPECT_EQ(sim.termination(), LanderTermination::kAtRest) << TerminationName(sim.termination());
  EXPECT_TRUE(sim.leg_contact(0));
  EXPECT_TRUE(sim.leg_contact(1));
  EXPECT_EQ(sim.observation()[6], 1.0);
  EXPECT_EQ(sim.observation()[7], 1.0);
  EXPECT_NEAR(sim.observation()[1], 0.0, 0.05);  // standing at the touchdown height
}

TEST(LunarLanderSimulator, FallingFlatOutCrashes) {
  LunarLanderSimulator sim(Calm());
  LanderStepResult last;
  while (!sim.done()) last = sim.Step(LanderDiscreteAction::kNoop);
  EXPECT_TRUE(sim.termination() == LanderTermination::kCrashed ||
              sim.termination() == LanderTermination::kOutOfBounds);
  EXPECT_EQ(last.reward, -100.0);
  EXPECT_THROW(sim.Step(LanderDiscreteAction::kNoop), std::logic_error);
}

TEST(LunarLanderSimulator, SameSeedAndActionsGiveTheIdenticalTrajectory) {
  auto run = [](uint64_t seed) {
    LunarLanderSimulator::Options o = Calm(seed);
    o.wind_power = 12.0;
    o.turbulence_power = 1.5;
    LunarLanderSimulator sim(o);
    std::vector<double> trace;
    for (int k = 0; !sim.done() && k < 300; ++k) {
      const LanderStepResult r = sim.Step(static_cast<LanderDiscreteAction>((k * 7 + k / 5) % 4));
      trace.insert(trace.end(), r.observation.data(), r.observation.data() + 8);
      trace.push_back(r.reward);
    }
    return trace;
  };
  EXPECT_EQ(run(9), run(9));
  EXPECT_NE(run(9), run(10));
}

TEST(LunarLanderSimulator, RejectsBadOptionsAndActions) {
  LunarLanderSimulator::Options o;
  o.wind_power = 21.0;
  EXPECT_THROW(LunarLanderSimulator{o}, InvalidArgument);
  o.wind_power = std::nan("");
  EXPECT_THROW(LunarLanderSimulator{o}, InvalidArgument);
  o = {};
  o.turbulence_power = -1.0;
  EXPECT_THROW(LunarLanderSimulator{o}, InvalidArgument);
  o = {};
  o.max_steps = 0;
  EXPECT_THROW(LunarLanderSimulator{o}, InvalidArgument);
  LunarLanderSimulator sim(Calm());
  EXPECT_THROW(sim.Step(LanderAction{std::nan(""), 0.0}), InvalidArgument);
  EXPECT_THROW(sim.leg_contact(2), InvalidArgument);
}

}  // namespace
}  // namespace cred
