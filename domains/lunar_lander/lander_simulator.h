#pragma once
// Gymnasium's LunarLander (v3) rebuilt on Box2D 2.4.1 from its published
// constants (DESIGN.md §6): a 20 × 13.33 world at 50 steps/s, gravity −10,
// 11-chunk terrain with a flat helipad at H/4 between chunks 4 and 6, a
// lander with two spring legs, a main engine and two side engines whose
// impulses are dispersed at random, and wind (a force on x) and turbulence (a
// torque) while no leg touches the ground.
//
// Every random quantity — terrain heights, the initial push, the wind and
// turbulence phase and each step's engine dispersion — is a pure function of
// (Options::seed, what, step), so a run is exactly reproducible from
// (seed, wind, turbulence, actions). Each simulator owns its b2World, so
// simulators on different threads never share state.
//
// Observation (Gymnasium's eight values): [x, y, vx, vy, angle,
// angular velocity, leg 0 contact, leg 1 contact], with x relative to the
// pad centre over W/2, y relative to the touchdown height over H/2, vx and vy
// scaled by (W/2)/FPS and (H/2)/FPS, and ω by 20/FPS. Leg 0 hangs on the
// lander's right (+x) side, leg 1 on its left, as in Gymnasium.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>

class b2World;
class b2Body;

namespace cred {

// Gymnasium's constants (world units are pixels / kLanderScale).
struct LanderConstants {
  static constexpr double kFps = 50.0;
  static constexpr double kScale = 30.0;
  static constexpr double kWidth = 600.0 / kScale;   // W
  static constexpr double kHeight = 400.0 / kScale;  // H
  static constexpr double kGravity = -10.0;
  static constexpr double kMainEnginePower = 13.0;
  static constexpr double kSideEnginePower = 0.6;
  static constexpr double kInitialRandom = 1000.0;  // bound of the initial push, N
  static constexpr int kChunks = 11;
  static constexpr double kLegAway = 20.0 / kScale;
  static constexpr double kLegDown = 18.0 / kScale;
  static constexpr double kHelipadY = kHeight / 4.0;
  // The lander centre's height when standing on the pad: observation y = 0.
  static constexpr double kTouchdownY = kHelipadY + kLegDown;
  static constexpr int kVelocityIterations = 180;
  static constexpr int kPositionIterations = 60;
  // The most solver iterations of either kind a simulator (or the planner's
  // search model) accepts.
  static constexpr int kMaxSolverIterations = 1000;
};

// The terrain of a seed: the chunk corners of the ground polyline.
struct LanderTerrain {
  std::array<double, LanderConstants::kChunks> x{};
  std::array<double, LanderConstants::kChunks> y{};
  double helipad_x1 = 0.0;
  double helipad_x2 = 0.0;
  double helipad_y = LanderConstants::kHelipadY;
  double pad_centre() const { return (helipad_x1 + helipad_x2) / 2.0; }
};

// Heights uniform in [0, H/2] per chunk corner, chunks 3..7 set to the pad
// height, smoothed over neighbours (with Gymnasium's wrap-around at the left
// end and its 0.33 factor).
LanderTerrain MakeLanderTerrain(uint64_t seed);

// Gymnasium's continuous action: main > 0 fires the main engine at
// (clip(main, 0, 1) + 1)/2 of its power; |lateral| > 0.5 fires the side
// engine of sign(lateral) at clip(|lateral|, 0.5, 1). Entries must be finite.
struct LanderAction {
  double main = 0.0;
  double lateral = 0.0;
};

// Gymnasium's discrete actions.
enum class LanderDiscreteAction { kNoop = 0, kLeftEngine = 1, kMainEngine = 2, kRightEngine = 3 };
LanderAction ToContinuous(LanderDiscreteAction action);

enum class LanderTermination {
  kRunning,      // not over
  kCrashed,      // the lander body touched the ground
  kOutOfBounds,  // |observation x| >= 1
  kAtRest,       // Box2D put the lander to sleep: it has come to rest
  kTimeLimit,    // Options::max_steps steps taken (Gymnasium's truncation)
};
const char* TerminationName(LanderTermination t);

using LanderObservation = Eigen::Matrix<double, 8, 1>;

struct LanderStepResult {
  LanderObservation observation;
  double reward = 0.0;  // Gymnasium's shaped reward of this step
  LanderTermination termination = LanderTermination::kRunning;
  double main_power = 0.0;  // fraction of the main engine's power used, [0, 1]
  double side_power = 0.0;  // of a side engine's
};

class LunarLanderSimulator {
 public:
  struct Options {
    uint64_t seed = 0;
    double wind_power = 0.0;        // peak wind force on x, [0, 20] (Gymnasium's range)
    double turbulence_power = 0.0;  // peak turbulence torque, [0, 5]
    int max_steps = 1000;           // Gymnasium's time limit
    // Box2D solver iterations per step. Gymnasium's 180/60 make the joints
    // stiff; fewer (Box2D's own defaults are 8/3) simulate a cheaper model
    // of the same lander, which a planner may search with before replaying
    // its choice at full fidelity.
    int velocity_iterations = LanderConstants::kVelocityIterations;
    int position_iterations = LanderConstants::kPositionIterations;
  };

  // Builds the world and takes Gymnasium's first no-op step (so the wind has
  // blown once and observation() is that step's). Throws InvalidArgument on
  // options out of range.
  explicit LunarLanderSimulator(const Options& options);
  ~LunarLanderSimulator();
  LunarLanderSimulator(const LunarLanderSimulator&) = delete;
  LunarLanderSimulator& operator=(const LunarLanderSimulator&) = delete;

  // One step of 1/50 s. Throws InvalidArgument on a non-finite action and
  // std::logic_error once the episode is over.
  LanderStepResult Step(const LanderAction& action);
  LanderStepResult Step(LanderDiscreteAction action) { return Step(ToContinuous(action)); }

  const Options& options() const { return options_; }
  const LanderTerrain& terrain() const { return terrain_; }
  const LanderObservation& observation() const { return observation_; }
  LanderTermination termination() const { return termination_; }
  bool done() const { return termination_ != LanderTermination::kRunning; }
  int steps() const { return steps_; }  // steps taken, the first no-op included

  // World-frame state of the lander body.
  Eigen::Vector2d position() const;
  Eigen::Vector2d velocity() const;
  double angle() const;
  double angular_velocity() const;
  double mass() const;  // of the lander body alone
  bool leg_contact(int leg) const;  // leg 0 (right) or 1 (left)
  bool lander_contact() const { return lander_touched_; }
  // The wind force applied in the last step (0 once a leg is down).
  double last_wind_force() const { return last_wind_; }

 private:
  class ContactListener;
  void UpdateObservation();

  Options options_;
  LanderTerrain terrain_;
  std::unique_ptr<b2World> world_;
  std::unique_ptr<ContactListener> listener_;
  b2Body* lander_ = nullptr;
  std::array<b2Body*, 2> legs_{};
  std::array<int, 2> leg_contacts_{};  // touching fixtures, so two ground edges count once
  bool lander_touched_ = false;
  int64_t wind_index_ = 0;
  int64_t torque_index_ = 0;
  uint64_t dispersion_seed_ = 0;
  int steps_ = 0;
  double prev_shaping_ = 0.0;
  bool have_shaping_ = false;
  double last_wind_ = 0.0;
  LanderObservation observation_ = LanderObservation::Zero();
  LanderTermination termination_ = LanderTermination::kRunning;
};

}  // namespace cred
