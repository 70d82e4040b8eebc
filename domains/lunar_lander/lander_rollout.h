#pragma once
// Rollouts of the lander under a policy, the descent features Φ they yield,
// and the parametric landing controller the planner optimises.
//
// Features over the descent — the steps from the first one to the first leg
// touchdown (or to the end of the episode if no leg ever touches):
//   Φ₀ vertical_speed      = mean downward speed −v_y / kLanderSpeedScale
//                            (2 m/s), about 0.5 for a cautious descent and
//                            1.5 for a fast one;
//   Φ₁ horizontal_position = mean (x − pad centre) / kLanderOffsetScale (the
//                            pad's width, 4 m), negative for an approach
//                            from the left, within about ±1.
// Scales are chosen so the features vary by O(1) between plans: preference
// likelihoods σ(β wᵀΔΦ) then discriminate at the paper's β = 1.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "domains/lunar_lander/lander_simulator.h"

namespace cred {

constexpr double kLanderSpeedScale = 2.0;   // m/s
constexpr double kLanderOffsetScale = 4.0;  // m, the helipad's width

// A policy: the action for the simulator's current state at step `step`.
using LanderPolicy = std::function<LanderAction(const LunarLanderSimulator& sim, int step)>;

struct LanderRolloutOptions {
  // Stop at the first leg touchdown (a search shortcut: a coarse solver
  // cannot hold the legs' joints on impact, so a search judges the touchdown
  // instead of simulating it; see LanderRollout::soft_touchdown).
  bool stop_at_touchdown = false;
  // Probability of replacing the policy's action by a uniformly random
  // discrete one, drawn from `seed` per step.
  double epsilon = 0.0;
  uint64_t seed = 0;
  bool record_path = true;
};

struct LanderRollout {
  Eigen::Vector2d features = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> path;  // lander centre per step, world units
  LanderTermination termination = LanderTermination::kRunning;  // kRunning: stopped at touchdown
  bool landed = false;       // both legs down, body untouched, centre over the pad
  int steps = 0;             // simulator steps, the first no-op included
  int descent_steps = 0;     // steps the features average over
  double final_offset = 0.0; // x − pad centre at the end
  // At the first touchdown: velocity and tilt, and whether they are within
  // what the legs absorb (|v_y| < 1, |v_x| < 0.8 m/s, |angle| < 0.2 rad, over
  // the pad). Touchdown speed is zero when no leg touched.
  Eigen::Vector2d touchdown_velocity = Eigen::Vector2d::Zero();
  double touchdown_angle = 0.0;
  bool soft_touchdown = false;
  // Why it did not land (empty when landed).
  std::string note;
};

// Runs one episode (see LanderRolloutOptions) and measures it. Throws
// InvalidArgument on bad options.
LanderRollout RunLanderRollout(const LunarLanderSimulator::Options& sim_options, const LanderPolicy& policy,
                               const LanderRolloutOptions& options);

// A PD landing controller with four free parameters (the planner's search
// space): it tracks a reference x that starts `offset` metres beside the pad
// and glides to the pad centre below `turn_height`, by tilting the main
// engine's thrust (side engines hold the tilt), and throttles for a descent
// rate of descent_speed + descent_gain·height. Engines are cut once a leg is
// down. Stateless, so one controller serves any number of threads.
class LandingController {
 public:
  struct Params {
    double offset = 0.0;         // m beside the pad centre, + right
    double turn_height = 5.0;    // m above touchdown where the glide to the pad starts
    double descent_speed = 1.0;  // m/s at touchdown
    double descent_gain = 0.3;   // 1/s, extra descent rate per metre of height
    Eigen::Vector4d ToVector() const { return {offset, turn_height, descent_speed, descent_gain}; }
    static Params FromVector(const Eigen::Vector4d& v) { return {v[0], v[1], v[2], v[3]}; }
  };
  // The box the planner searches.
  static Eigen::Vector4d LowerBounds() { return {-6.0, 1.0, 0.3, 0.1}; }
  static Eigen::Vector4d UpperBounds() { return {6.0, 10.0, 0.9, 0.8}; }

  LandingController(const Params& params, double pad_centre) : p_(params), pad_centre_(pad_centre) {}
  LanderAction Act(const LunarLanderSimulator& sim) const;
  const Params& params() const { return p_; }

 private:
  Params p_;
  double pad_centre_;
};

}  // namespace cred
