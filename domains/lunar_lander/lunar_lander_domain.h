#pragma once
// The Lunar Lander domain (DESIGN.md §6, the paper's first domain).
//
// θ = [wind power] ∈ [1, 20]: the peak of Gymnasium's wind force on x while
// airborne. Turbulence is an option of the domain (default 0: off), not part
// of θ. Terrain, initial push, wind phase and dispersion come from
// Options::seed, so an environment is fully determined by (seed, θ).
// Features Φ = [vertical_speed, horizontal_position] over the descent
// (lander_rollout.h). Plans: LandingPlanner (CEM over a landing controller);
// random rollouts: uniformly random discrete actions, Gymnasium's
// action_space.sample(). Trajectory::path is the lander centre, one point per step, in
// world units (x right, y up, pad centre at x = 10), thinned to at most 150
// points; states are the step indices of those points.
// The paper's user study has no Lunar Lander: user_study_weights() is empty.

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/memo_cache.h"
#include "common/domain.h"
#include "domains/lunar_lander/landing_planner.h"
#include "domains/lunar_lander/lander_simulator.h"

namespace cred {

class LunarLanderEnvironment : public Environment {
 public:
  explicit LunarLanderEnvironment(Eigen::VectorXd theta) : theta_(std::move(theta)) {}
  const Eigen::VectorXd& theta() const override { return theta_; }
  double wind_power() const { return theta_[0]; }

 private:
  Eigen::VectorXd theta_;
};

class LunarLanderDomain : public Domain {
 public:
  struct Options {
    uint64_t seed = 0;              // terrain, initial push, wind phase, dispersion
    double turbulence_power = 0.0;  // [0, 5]
    double default_wind_power = 10.0;
    LandingPlanner::Options planner;
    // Feature ranges (computed on first use, then cached): plans for
    // range_weights unit w evenly around the circle and range_rollouts random
    // rollouts in each of range_environments wind powers spread over [1, 20].
    int range_environments = 3;
    int range_weights = 8;
    int range_rollouts = 8;
  };

  explicit LunarLanderDomain(const Options& options);

  std::string name() const override { return "lunar-lander"; }
  const ParameterSpace& parameter_space() const override { return parameter_space_; }
  const std::vector<std::string>& feature_names() const override { return feature_names_; }
  Eigen::VectorXd default_theta() const override;
  std::shared_ptr<const Environment> MakeEnvironment(const Eigen::VectorXd& theta) const override;
  // reached_goal: the lander came to rest on the pad on both legs.
  Trajectory Plan(const Environment& env, const Eigen::VectorXd& w) const override;
  std::vector<Trajectory> RandomRollouts(const Environment& env, int count, uint64_t seed) const override;
  // The plan's controller for w, with a random discrete action at probability
  // epsilon. The plan of each (θ, w) is computed once and kept (MBP asks for
  // hundreds of rollouts of one w per round; the plan is deterministic, so
  // the rollouts are the same as with a fresh plan each time).
  Trajectory EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w, double epsilon,
                                  uint64_t seed) const override;
  FeatureRanges feature_ranges() const override;
  // 10: plans for random unit w differ by a median |wᵀΔΦ| of 0.34 (0.61 on
  // the ideal envelope). The features are means over the descent where the
  // paper's are sums over its steps, a likelihood sharper by their number.
  // At 10 CRED reaches the paper's checkpoints over three seeds, at 3 not
  // (docs/domain-lunar-lander.md).
  double likelihood_beta() const override { return 10.0; }
  // Terrain, pad, a wind arrow scaled by θ, and trajectories A (blue, solid)
  // and B (magenta, dashed) with their touchdown points.
  std::string DrawSvg(const Environment& env, const std::vector<const Trajectory*>& trajectories) const override;

  const Options& options() const { return options_; }
  const LanderTerrain& terrain() const { return terrain_; }
  // The simulator options of env.
  LunarLanderSimulator::Options SimulatorOptions(const Environment& env) const;

 private:
  const LunarLanderEnvironment& Cast(const Environment& env) const;
  Trajectory ToTrajectory(const LanderRollout& rollout) const;
  // The planner's controller parameters for (sim, w), from the cache or planned.
  LandingController::Params PlannedController(const LunarLanderSimulator::Options& sim,
                                              const Eigen::VectorXd& w) const;

  Options options_;
  LanderTerrain terrain_;
  LandingPlanner planner_;
  ParameterSpace parameter_space_;
  std::vector<std::string> feature_names_ = {"vertical_speed", "horizontal_position"};
  mutable std::once_flag ranges_once_;
  mutable FeatureRanges ranges_;
  // (wind power, w) → the planned controller.
  MemoCache<LandingController::Params> plans_;
};

}  // namespace cred
