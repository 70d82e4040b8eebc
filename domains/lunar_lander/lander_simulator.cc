#include "domains/lunar_lander/lander_simulator.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/check.h"
#include "common/seed.h"

namespace cred {
namespace {

using C = LanderConstants;
constexpr double kPi = 3.14159265358979323846;

// Seed streams, one per random quantity.
enum Stream : uint64_t {
  kTerrainStream = 0,
  kPushStream = 100,
  kWindStream = 102,
  kTorqueStream = 103,
  kDispersionStream = 200,
};

// Uniform in [lo, hi) from a 64-bit draw.
double UniformFrom(uint64_t bits, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(bits >> 11) * 0x1.0p-53);
}

// Gymnasium's wind and turbulence profile: tanh(sin(0.02k) + sin(0.01πk)).
double Gust(int64_t k) {
  const double t = static_cast<double>(k);
  return std::tanh(std::sin(0.02 * t) + std::sin(0.01 * kPi * t));
}

}  // namespace

LanderTerrain MakeLanderTerrain(uint64_t seed) {
  constexpr int n = C::kChunks;
  std::array<double, n + 1> height{};
  for (int i = 0; i <= n; ++i)
    height[i] = UniformFrom(DeriveSeed(DeriveSeed(seed, kTerrainStream), i), 0.0, C::kHeight / 2);
  for (int i = n / 2 - 2; i <= n / 2 + 2; ++i) height[i] = C::kHelipadY;
  LanderTerrain terrain;
  for (int i = 0; i < n; ++i) {
    terrain.x[i] = C::kWidth / (n - 1) * i;
    const double left = height[i == 0 ? n : i - 1];  // Python's height[-1]
    terrain.y[i] = 0.33 * (left + height[i] + height[i + 1]);
  }
  terrain.helipad_x1 = terrain.x[n / 2 - 1];
  terrain.helipad_x2 = terrain.x[n / 2 + 1];
  return terrain;
}

LanderAction ToContinuous(LanderDiscreteAction action) {
  switch (action) {
    case LanderDiscreteAction::kMainEngine: return {1.0, 0.0};
    case LanderDiscreteAction::kLeftEngine: return {0.0, -1.0};
    case LanderDiscreteAction::kRightEngine: return {0.0, 1.0};
    case LanderDiscreteAction::kNoop: break;
  }
  return {0.0, 0.0};
}

const char* TerminationName(LanderTermination t) {
  switch (t) {
    case LanderTermination::kRunning: return "running";
    case LanderTermination::kCrashed: return "crashed";
    case LanderTermination::kOutOfBounds: return "out of bounds";
    case LanderTermination::kAtRest: return "at rest";
    case LanderTermination::kTimeLimit: return "time limit";
  }
  return "?";
}

// Gymnasium's contact detector: the lander body touching anything ends the
// episode; legs count their touching fixtures.
class LunarLanderSimulator::ContactListener : public b2ContactListener {
 public:
  explicit ContactListener(LunarLanderSimulator* sim) : sim_(sim) {}
  void BeginContact(b2Contact* contact) override { Update(contact, +1); }
  void EndContact(b2Contact* contact) override { Update(contact, -1); }

 private:
  void Update(b2Contact* contact, int delta) {
    for (const b2Body* body : {contact->GetFixtureA()->GetBody(), contact->GetFixtureB()->GetBody()}) {
      if (body == sim_->lander_ && delta > 0) sim_->lander_touched_ = true;
      for (int i = 0; i < 2; ++i)
        if (body == sim_->legs_[i]) sim_->leg_contacts_[i] = std::max(0, sim_->leg_contacts_[i] + delta);
    }
  }
  LunarLanderSimulator* sim_;
};

LunarLanderSimulator::LunarLanderSimulator(const Options& options)
    : options_(options), terrain_(MakeLanderTerrain(options.seed)) {
  CRED_CHECK_ARG(std::isfinite(options.wind_power) && options.wind_power >= 0.0 && options.wind_power <= 20.0,
                 "wind_power = " << options.wind_power << " is outside [0, 20]");
  CRED_CHECK_ARG(std::isfinite(options.turbulence_power) && options.turbulence_power >= 0.0 &&
                     options.turbulence_power <= 5.0,
                 "turbulence_power = " << options.turbulence_power << " is outside [0, 5]");
  CRED_CHECK_ARG(options.max_steps >= 1 && options.max_steps <= 1000000,
                 "max_steps = " << options.max_steps << " is outside [1, 1000000]");
  CRED_CHECK_ARG(options.velocity_iterations >= 1 && options.velocity_iterations <= C::kMaxSolverIterations &&
                     options.position_iterations >= 1 && options.position_iterations <= C::kMaxSolverIterations,
                 "solver iterations " << options.velocity_iterations << "/" << options.position_iterations
                                      << " are outside [1, " << C::kMaxSolverIterations << "]");
  const uint64_t seed = options.seed;
  world_ = std::make_unique<b2World>(b2Vec2(0.0f, static_cast<float>(C::kGravity)));
  listener_ = std::make_unique<ContactListener>(this);
  world_->SetContactListener(listener_.get());

  // The moon: a flat bottom edge and one edge per terrain chunk.
  b2BodyDef moon_def;
  b2Body* moon = world_->CreateBody(&moon_def);
  b2EdgeShape bottom;
  bottom.SetTwoSided(b2Vec2(0.0f, 0.0f), b2Vec2(static_cast<float>(C::kWidth), 0.0f));
  moon->CreateFixture(&bottom, 0.0f);
  for (int i = 0; i + 1 < C::kChunks; ++i) {
    b2EdgeShape edge;
    edge.SetTwoSided(b2Vec2(static_cast<float>(terrain_.x[i]), static_cast<float>(terrain_.y[i])),
                     b2Vec2(static_cast<float>(terrain_.x[i + 1]), static_cast<float>(terrain_.y[i + 1])));
    b2FixtureDef fixture;
    fixture.shape = &edge;
    fixture.density = 0.0f;
    fixture.friction = 0.1f;
    moon->CreateFixture(&fixture);
  }

  // The lander at the top centre.
  const float x0 = static_cast<float>(C::kWidth / 2), y0 = static_cast<float>(C::kHeight);
  b2BodyDef lander_def;
  lander_def.type = b2_dynamicBody;
  lander_def.position.Set(x0, y0);
  lander_ = world_->CreateBody(&lander_def);
  const double poly[6][2] = {{-14, 17}, {-17, 0}, {-17, -10}, {17, -10}, {17, 0}, {14, 17}};
  b2Vec2 points[6];
  for (int i = 0; i < 6; ++i)
    points[i].Set(static_cast<float>(poly[i][0] / C::kScale), static_cast<float>(poly[i][1] / C::kScale));
  b2PolygonShape hull;
  hull.Set(points, 6);
  b2FixtureDef hull_fixture;
  hull_fixture.shape = &hull;
  hull_fixture.density = 5.0f;
  hull_fixture.friction = 0.1f;
  hull_fixture.restitution = 0.0f;
  hull_fixture.filter.categoryBits = 0x0010;
  hull_fixture.filter.maskBits = 0x0001;
  lander_->CreateFixture(&hull_fixture);
  const uint64_t push = DeriveSeed(seed, kPushStream);
  lander_->ApplyForceToCenter(
      b2Vec2(static_cast<float>(UniformFrom(DeriveSeed(push, 0), -C::kInitialRandom, C::kInitialRandom)),
             static_cast<float>(UniformFrom(DeriveSeed(push, 1), -C::kInitialRandom, C::kInitialRandom))),
      true);

  // Legs: i = −1 is leg 0 (on the right), i = +1 leg 1, each on a motorised
  // revolute joint that springs it outwards within its limits.
  for (int k = 0; k < 2; ++k) {
    const int i = k == 0 ? -1 : 1;
    b2BodyDef leg_def;
    leg_def.type = b2_dynamicBody;
    leg_def.position.Set(x0 - static_cast<float>(i * C::kLegAway), y0);
    leg_def.angle = static_cast<float>(i * 0.05);
    legs_[k] = world_->CreateBody(&leg_def);
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(2.0 / C::kScale), static_cast<float>(8.0 / C::kScale));
    b2FixtureDef leg_fixture;
    leg_fixture.shape = &box;
    leg_fixture.density = 1.0f;
    leg_fixture.restitution = 0.0f;
    leg_fixture.filter.categoryBits = 0x0020;
    leg_fixture.filter.maskBits = 0x0001;
    legs_[k]->CreateFixture(&leg_fixture);
    b2RevoluteJointDef joint;
    joint.bodyA = lander_;
    joint.bodyB = legs_[k];
    joint.localAnchorA.Set(0.0f, 0.0f);
    joint.localAnchorB.Set(static_cast<float>(i * C::kLegAway), static_cast<float>(C::kLegDown));
    joint.enableMotor = true;
    joint.enableLimit = true;
    joint.maxMotorTorque = 40.0f;
    joint.motorSpeed = static_cast<float>(0.3 * i);
    joint.lowerAngle = static_cast<float>(i == -1 ? 0.9 - 0.5 : -0.9);
    joint.upperAngle = static_cast<float>(i == -1 ? 0.9 : -0.9 + 0.5);
    world_->CreateJoint(&joint);
  }

  // Gymnasium draws the phase indices as integers in [−9999, 9999).
  wind_index_ = static_cast<int64_t>(DeriveSeed(seed, kWindStream) % 19998) - 9999;
  torque_index_ = static_cast<int64_t>(DeriveSeed(seed, kTorqueStream) % 19998) - 9999;
  dispersion_seed_ = DeriveSeed(seed, kDispersionStream);
  Step(LanderAction{});
}

LunarLanderSimulator::~LunarLanderSimulator() = default;

LanderStepResult LunarLanderSimulator::Step(const LanderAction& action) {
  CRED_CHECK_ARG(std::isfinite(action.main) && std::isfinite(action.lateral),
                 "action (" << action.main << ", " << action.lateral << ") is not finite");
  if (done()) throw std::logic_error(std::string("lunar lander episode is over: ") + TerminationName(termination_));

  last_wind_ = 0.0;
  if ((options_.wind_power > 0.0 || options_.turbulence_power > 0.0) && leg_contacts_[0] == 0 &&
      leg_contacts_[1] == 0) {
    last_wind_ = Gust(wind_index_++) * options_.wind_power;
    lander_->ApplyForceToCenter(b2Vec2(static_cast<float>(last_wind_), 0.0f), true);
    lander_->ApplyTorque(static_cast<float>(Gust(torque_index_++) * options_.turbulence_power), true);
  }

  const double angle = lander_->GetAngle();
  const double tip[2] = {std::sin(angle), std::cos(angle)};
  const double side[2] = {-tip[1], tip[0]};
  const uint64_t step_seed = DeriveSeed(dispersion_seed_, static_cast<uint64_t>(steps_));
  const double dispersion[2] = {UniformFrom(DeriveSeed(step_seed, 0), -1.0, 1.0) / C::kScale,
                                UniformFrom(DeriveSeed(step_seed, 1), -1.0, 1.0) / C::kScale};
  const b2Vec2 pos = lander_->GetPosition();

  LanderStepResult result;
  if (action.main > 0.0) {
    result.main_power = (std::clamp(action.main, 0.0, 1.0) + 1.0) * 0.5;
    const double along = 4.0 / C::kScale + 2.0 * dispersion[0];
    const double ox = tip[0] * along + side[0] * dispersion[1];
    const double oy = -tip[1] * along - side[1] * dispersion[1];
    const double k = C::kMainEnginePower * result.main_power;
    lander_->ApplyLinearImpulse(b2Vec2(static_cast<float>(-ox * k), static_cast<float>(-oy * k)),
                                b2Vec2(static_cast<float>(pos.x + ox), static_cast<float>(pos.y + oy)), true);
  }
  if (std::abs(action.lateral) > 0.5) {
    const double direction = action.lateral > 0.0 ? 1.0 : -1.0;
    result.side_power = std::clamp(std::abs(action.lateral), 0.5, 1.0);
    const double across = 3.0 * dispersion[1] + direction * 12.0 / C::kScale;
    const double ox = tip[0] * dispersion[0] + side[0] * across;
    const double oy = -tip[1] * dispersion[0] - side[1] * across;
    const double k = C::kSideEnginePower * result.side_power;
    lander_->ApplyLinearImpulse(
        b2Vec2(static_cast<float>(-ox * k), static_cast<float>(-oy * k)),
        b2Vec2(static_cast<float>(pos.x + ox - tip[0] * 17.0 / C::kScale),
               static_cast<float>(pos.y + oy + tip[1] * 14.0 / C::kScale)),
        true);
  }

  world_->Step(static_cast<float>(1.0 / C::kFps), options_.velocity_iterations, options_.position_iterations);
  ++steps_;
  UpdateObservation();

  const LanderObservation& s = observation_;
  const double shaping = -100.0 * std::hypot(s[0], s[1]) - 100.0 * std::hypot(s[2], s[3]) -
                         100.0 * std::abs(s[4]) + 10.0 * s[6] + 10.0 * s[7];
  if (have_shaping_) result.reward = shaping - prev_shaping_;
  prev_shaping_ = shaping;
  have_shaping_ = true;
  result.reward -= 0.30 * result.main_power + 0.03 * result.side_power;

  if (lander_touched_) {
    termination_ = LanderTermination::kCrashed;
  } else if (std::abs(s[0]) >= 1.0) {
    termination_ = LanderTermination::kOutOfBounds;
  } else if (!lander_->IsAwake()) {
    termination_ = LanderTermination::kAtRest;
  } else if (steps_ >= options_.max_steps) {
    termination_ = LanderTermination::kTimeLimit;
  }
  if (termination_ == LanderTermination::kCrashed || termination_ == LanderTermination::kOutOfBounds)
    result.reward = -100.0;
  if (termination_ == LanderTermination::kAtRest) result.reward = 100.0;
  result.observation = observation_;
  result.termination = termination_;
  return result;
}

void LunarLanderSimulator::UpdateObservation() {
  const b2Vec2 p = lander_->GetPosition();
  const b2Vec2 v = lander_->GetLinearVelocity();
  const double half_w = C::kWidth / 2, half_h = C::kHeight / 2;
  observation_ << (p.x - half_w) / half_w, (p.y - C::kTouchdownY) / half_h, v.x * half_w / C::kFps,
      v.y * half_h / C::kFps, lander_->GetAngle(), 20.0 * lander_->GetAngularVelocity() / C::kFps,
      leg_contacts_[0] > 0 ? 1.0 : 0.0, leg_contacts_[1] > 0 ? 1.0 : 0.0;
}

Eigen::Vector2d LunarLanderSimulator::position() const {
  const b2Vec2 p = lander_->GetPosition();
  return {p.x, p.y};
}
Eigen::Vector2d LunarLanderSimulator::velocity() const {
  const b2Vec2 v = lander_->GetLinearVelocity();
  return {v.x, v.y};
}
double LunarLanderSimulator::angle() const { return lander_->GetAngle(); }
double LunarLanderSimulator::angular_velocity() const { return lander_->GetAngularVelocity(); }
double LunarLanderSimulator::mass() const { return lander_->GetMass(); }
bool LunarLanderSimulator::leg_contact(int leg) const {
  CRED_CHECK_ARG(leg == 0 || leg == 1, "leg = " << leg << " is not 0 or 1");
  return leg_contacts_[leg] > 0;
}

}  // namespace cred

// Box2D 2.4 times the phases of every step with b2Timer (a gettimeofday at
// each call) only to fill b2World::GetProfile(), which nothing here reads; perf
// put about a fifth of a landing plan's time in those timers
// (docs/benchmarks.md). libbox2d calls b2Timer through its PLT, so these
// definitions, in the executable, take the place of the library's own for
// every world (the dynamic linker binds to the executable's symbols first):
// the physics is untouched, the profile reads 0.
b2Timer::b2Timer() : m_start_sec(0), m_start_usec(0) {}
void b2Timer::Reset() {}
float b2Timer::GetMilliseconds() const { return 0.0f; }
