#pragma once
// The counterfactual planner of the Lunar Lander: for a reward weight w and
// an environment, the landing that maximises wᵀΦ among those that land
// safely on the pad with features inside the planner's envelope, an ellipse
// of feature vectors around a nominal landing. Trajectory optimisation over
// the deterministic simulator, not RL: the cross-entropy method (Rubinstein
// 1999) over the three set-points of a LandingController, warm-started at
// the set-points that roughly yield w's best feature vector on the ellipse.
//
// Why the envelope: the mean offset a landing can hold grows with the time
// it spends descending, so the set of reachable features is not convex and
// wᵀΦ alone has about three maximisers (fast and central, slow far left,
// slow far right): plans for different w repeat. Over an ellipse the
// maximiser of wᵀΦ is unique and moves continuously with the direction of w
// (and no other plan on the ellipse scores better under w). The wind still
// shapes the plans: the envelope's edge is not reachable everywhere in
// strong wind, and the plan is then the best landing the wind allows.
//
// Candidates are scored on a cheaper solver setting of the same simulator
// up to the first touchdown, which must be soft (LanderRollout::
// soft_touchdown) and, stricter, within 1.1 m of the pad centre with little
// drift and tilt; the best few are then replayed at Gymnasium's fidelity
// and the first that lands there is the plan, so the returned trajectory is
// exactly what the simulator does.
//
// Pure and thread-safe: every rollout has its own b2World and the sampler is
// seeded from Options::seed only.

#include <Eigen/Core>
#include <cstdint>

#include "domains/lunar_lander/lander_rollout.h"
#include "domains/lunar_lander/lander_simulator.h"

namespace cred {

class LandingPlanner {
 public:
  struct Options {
    int iterations = 3;     // CEM iterations at most
    int population = 12;    // candidates per iteration
    int elites = 4;         // best candidates refitting the sampling distribution
    // Stop early once the best score has improved by less than this over
    // the last two iterations.
    double tolerance = 1e-3;
    // Solver iterations of the search model (full fidelity: 180/60). 4/2
    // with 3 CEM iterations costs a third less than the earlier 12/4 with 4;
    // over three seeds of CRED's Lunar Lander experiment its accuracy was the
    // earlier one's within the spread, lower in the mean
    // (docs/domain-lunar-lander.md, "The search model's cost").
    int search_velocity_iterations = 4;
    int search_position_iterations = 2;
    int replay_candidates = 4;  // best distinct candidates replayed at full fidelity
    // Score penalty of a candidate whose touchdown is not soft in the search
    // model, plus 1 per metre it ends from the pad centre and per m/s of
    // touchdown speed (so CEM drifts towards soft landings on the pad).
    double failure_penalty = 10.0;
    // The envelope: features c + diag(r)·z with ‖z‖ ≤ 1, in feature units
    // (lander_rollout.h), inscribed in what the controller reaches in light
    // wind (a far offset caps the mean speed near 1 m/s: the way out and back).
    // A candidate outside it loses envelope_penalty per unit of ‖z‖
    // beyond 1 (an exact penalty: more than any unit w gains there).
    Eigen::Vector2d envelope_centre{2.3, 0.0};
    Eigen::Vector2d envelope_radii{0.9, 0.8};
    double envelope_penalty = 2.0;
    uint64_t seed = 1;
  };

  struct Summary {
    LanderRollout rollout;  // the plan at full fidelity (rollout.landed: success)
    LandingController::Params params;
    double score = 0.0;      // the plan's penalised wᵀΦ (search model)
    int iterations = 0;      // CEM iterations run
    int search_rollouts = 0;
    int search_steps = 0;    // simulator steps spent searching
    int replays = 0;         // full-fidelity replays
  };

  explicit LandingPlanner(const Options& options);

  // Plans in the world of `sim` (its seed, wind and turbulence; solver
  // iterations are the planner's). Throws InvalidArgument on a w that is not
  // 2 finite numbers.
  Summary Plan(const LunarLanderSimulator::Options& sim, const Eigen::Vector2d& w) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

// The maximiser of wᵀΦ over the envelope of `options` (where the planner
// aims), for w ≠ 0; the envelope's centre for w = 0.
Eigen::Vector2d EnvelopeTarget(const LandingPlanner::Options& options, const Eigen::Vector2d& w);

// The full-fidelity episode of the landing controller with `params`.
LanderRollout FlyController(const LunarLanderSimulator::Options& sim, const LandingController::Params& params,
                            const LanderRolloutOptions& options = {});

}  // namespace cred
