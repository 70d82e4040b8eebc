#pragma once
// Rollouts of the lander under a policy, the descent features Φ they yield,
// and the parametric landing controller the planner optimises.
//
// Features over the descent — the steps from the first one to the first leg
// touchdown (or to the end of the episode if no leg ever touches):
//   Φ₀ vertical_speed      = mean downward speed −v_y / kLanderSpeedScale
//                            (0.5 m/s), about 1.4 for a cautious descent
//                            and 4 for a fast one;
//   Φ₁ horizontal_position = mean (x − pad centre) / kLanderOffsetScale (the
//                            pad's half-width, 2 m), negative for an
//                            approach from the left, within about ±2.
// Scales are chosen so the features of plans for different w differ by
// about 1 and by as much in either feature (the planner's envelope spans
// 1.8 × 1.6): preference likelihoods σ(β wᵀΔΦ) then discriminate at the
// paper's β = 1, and queries that trade speed inform as much as those that
// trade side.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "domains/lunar_lander/lander_simulator.h"

namespace cred {

constexpr double kLanderSpeedScale = 0.5;   // m/s
constexpr double kLanderOffsetScale = 2.0;  // m, half the helipad's width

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

// A set-point landing controller with three free parameters (the planner's
// search space), each steering one feature directly so the features vary
// smoothly with them: it descends at `descent_speed` (braking before the
// pad so the legs touch at 0.3 m/s), holds `offset` metres beside the pad
// while there is height to spare for the way back, and glides to
// `touchdown_offset` on the pad. It tilts the main engine's thrust (side
// engines hold the tilt) with a feed-forward against the simulator's wind,
// climbs over terrain higher than the pad between it and the pad, and cuts
// the engines once a leg is down. Stateless, so one controller serves any
// number of threads.
class LandingController {
 public:
  struct Params {
    double descent_speed = 1.5;     // m/s, held from the start down to the braking height
    double offset = 0.0;            // m beside the pad centre on the way down, + right
    double touchdown_offset = 0.0;  // m from the pad centre where the legs come down
    Eigen::Vector3d ToVector() const { return {descent_speed, offset, touchdown_offset}; }
    static Params FromVector(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }
  };
  // The box the planner searches: slower than 0.8 m/s runs into the
  // 1000-step limit, faster than 4 m/s cannot brake in time; the touchdown
  // stays 1.2 m inside the 4 m pad (nearer its edge, a landing may slide off).
  static Eigen::Vector3d LowerBounds() { return {0.8, -6.0, -0.8}; }
  static Eigen::Vector3d UpperBounds() { return {4.0, 6.0, 0.8}; }

  LandingController(const Params& params, double pad_centre) : p_(params), pad_centre_(pad_centre) {}
  LanderAction Act(const LunarLanderSimulator& sim) const;
  const Params& params() const { return p_; }

 private:
  Params p_;
  double pad_centre_;
};

}  // namespace cred
