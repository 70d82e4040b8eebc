#include "domains/lunar_lander/landing_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "common/check.h"
#include "common/seed.h"

namespace cred {
namespace {

// A standard normal from two 64-bit draws (Box–Muller).
double Normal(uint64_t a, uint64_t b) {
  const double u = 1.0 - static_cast<double>(a >> 11) * 0x1.0p-53;  // (0, 1]
  const double v = static_cast<double>(b >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u)) * std::cos(6.283185307179586 * v);
}

constexpr double kSafeTouchdown = 1.1;  // m from the pad centre

struct Candidate {
  Eigen::Vector3d x;
  double score = 0.0;
  bool landed = false;
};

}  // namespace

LanderRollout FlyController(const LunarLanderSimulator::Options& sim, const LandingController::Params& params,
                            const LanderRolloutOptions& options) {
  const LandingController controller(params, MakeLanderTerrain(sim.seed).pad_centre());
  return RunLanderRollout(
      sim, [&controller](const LunarLanderSimulator& s, int) { return controller.Act(s); }, options);
}

LandingPlanner::LandingPlanner(const Options& options) : options_(options) {
  const Options& o = options_;
  CRED_CHECK_ARG(o.iterations >= 1 && o.iterations <= 1000, "iterations = " << o.iterations << " is outside [1, 1000]");
  CRED_CHECK_ARG(o.population >= 2 && o.population <= 10000, "population = " << o.population << " is outside [2, 10000]");
  CRED_CHECK_ARG(o.elites >= 1 && o.elites <= o.population,
                 "elites = " << o.elites << " is outside [1, population = " << o.population << "]");
  CRED_CHECK_ARG(std::isfinite(o.tolerance) && o.tolerance >= 0.0, "tolerance = " << o.tolerance << " must be >= 0");
  constexpr int kMax = LanderConstants::kMaxSolverIterations;
  CRED_CHECK_ARG(o.search_velocity_iterations >= 1 && o.search_velocity_iterations <= kMax &&
                     o.search_position_iterations >= 1 && o.search_position_iterations <= kMax,
                 "search solver iterations " << o.search_velocity_iterations << "/" << o.search_position_iterations
                                             << " are outside [1, " << kMax << "]");
  CRED_CHECK_ARG(o.replay_candidates >= 1, "replay_candidates = " << o.replay_candidates << " must be >= 1");
  CRED_CHECK_ARG(std::isfinite(o.failure_penalty) && o.failure_penalty >= 0.0,
                 "failure_penalty = " << o.failure_penalty << " must be >= 0");
  CRED_CHECK_ARG(o.envelope_centre.allFinite() && o.envelope_radii.allFinite() && (o.envelope_radii.array() > 0.0).all(),
                 "envelope centre [" << o.envelope_centre.transpose() << "] and radii [" << o.envelope_radii.transpose()
                                     << "] must be finite, the radii > 0");
  CRED_CHECK_ARG(std::isfinite(o.envelope_penalty) && o.envelope_penalty >= 0.0,
                 "envelope_penalty = " << o.envelope_penalty << " must be >= 0");
}

Eigen::Vector2d EnvelopeTarget(const LandingPlanner::Options& options, const Eigen::Vector2d& w) {
  // argmax wᵀ(c + Rz) over ‖z‖ ≤ 1 is z = Rw / ‖Rw‖.
  const Eigen::Vector2d rw = options.envelope_radii.cwiseProduct(w);
  const double n = rw.norm();
  if (!(n > 1e-12)) return options.envelope_centre;
  return options.envelope_centre + options.envelope_radii.cwiseProduct(rw / n);
}

LandingPlanner::Summary LandingPlanner::Plan(const LunarLanderSimulator::Options& sim,
                                             const Eigen::Vector2d& w) const {
  CRED_CHECK_ARG(w.allFinite(), "w = [" << w.transpose() << "] is not finite");
  const Options& o = options_;
  const Eigen::Vector3d lo = LandingController::LowerBounds(), hi = LandingController::UpperBounds();
  LunarLanderSimulator::Options search = sim;
  search.velocity_iterations = o.search_velocity_iterations;
  search.position_iterations = o.search_position_iterations;
  LanderRolloutOptions search_rollout;
  search_rollout.stop_at_touchdown = true;
  search_rollout.record_path = false;

  Summary summary;
  auto score = [&](const Eigen::Vector2d& features) {
    const double outside = ((features - o.envelope_centre).cwiseQuotient(o.envelope_radii)).norm() - 1.0;
    return w.dot(features) - o.envelope_penalty * std::max(outside, 0.0);
  };
  auto evaluate = [&](const Eigen::Vector3d& x) {
    const LanderRollout r = FlyController(search, LandingController::Params::FromVector(x), search_rollout);
    ++summary.search_rollouts;
    summary.search_steps += r.steps;
    // Stricter than soft_touchdown, which the search model's softer legs
    // pass more easily: the legs come down about 0.9 m either side of the
    // centre, so further out than kSafeTouchdown one may tip over the pad's
    // edge and slide, and drift or tilt may put the body down at full fidelity.
    const bool safe = r.soft_touchdown && std::abs(r.final_offset) < kSafeTouchdown &&
                      std::abs(r.touchdown_velocity.x()) < 0.4 && std::abs(r.touchdown_angle) < 0.15;
    Candidate c{x, score(r.features), safe};
    if (!c.landed) c.score -= o.failure_penalty + std::abs(r.final_offset) + r.touchdown_velocity.norm();
    return c;
  };

  // Warm start: the set-points that roughly give the envelope's best feature
  // vector for w. In light wind the mean descent speed is about 0.8 of the
  // set speed (the start and the braking are slower) and the mean offset
  // about half the held one (the way out and back); the search corrects the
  // rest.
  const Eigen::Vector2d target = EnvelopeTarget(o, w);
  const double target_offset = target[1] * kLanderOffsetScale;
  Eigen::Vector3d mean(target[0] * kLanderSpeedScale / 0.8, target_offset / 0.5,
                       std::clamp(target_offset, -1.0, 1.0));
  mean = mean.cwiseMax(lo).cwiseMin(hi);
  Eigen::Vector3d sigma = (hi - lo) / 8.0;
  const Eigen::Vector3d sigma_floor = (hi - lo) * 0.01;

  std::vector<Candidate> history;
  std::vector<double> best_by_iteration;
  double best = -std::numeric_limits<double>::infinity();
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<Candidate> population;
    for (int k = 0; k < o.population; ++k) {
      Eigen::Vector3d x = mean;
      if (k > 0) {  // every iteration tries its mean itself
        const uint64_t s = DeriveSeed(DeriveSeed(o.seed, static_cast<uint64_t>(it)), static_cast<uint64_t>(k));
        for (int j = 0; j < 3; ++j)
          x[j] += sigma[j] * Normal(DeriveSeed(s, 2 * j), DeriveSeed(s, 2 * j + 1));
        x = x.cwiseMax(lo).cwiseMin(hi);
      }
      population.push_back(evaluate(x));
    }
    std::sort(population.begin(), population.end(),
              [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    mean.setZero();
    for (int e = 0; e < o.elites; ++e) mean += population[e].x / o.elites;
    Eigen::Vector3d var = Eigen::Vector3d::Zero();
    for (int e = 0; e < o.elites; ++e) var += (population[e].x - mean).cwiseAbs2() / o.elites;
    sigma = var.cwiseSqrt().cwiseMax(sigma_floor);
    history.insert(history.end(), population.begin(), population.end());
    best = std::max(best, population.front().score);
    best_by_iteration.push_back(best);
    summary.iterations = it + 1;
    if (it >= 2 && best - best_by_iteration[it - 2] < o.tolerance) break;
  }

  // Replay the best distinct candidates (soft touchdowns first) at full
  // fidelity; the first that lands is the plan (up to the first touchdown
  // the two solver settings fly alike, so its features are the search's).
  std::stable_sort(history.begin(), history.end(), [](const Candidate& a, const Candidate& b) {
    if (a.landed != b.landed) return a.landed;
    return a.score > b.score;
  });
  std::vector<Eigen::Vector3d> replayed;
  for (const Candidate& c : history) {
    if (static_cast<int>(replayed.size()) >= o.replay_candidates) break;
    if (std::any_of(replayed.begin(), replayed.end(), [&](const Eigen::Vector3d& x) { return (x - c.x).norm() < 1e-9; }))
      continue;
    replayed.push_back(c.x);
    const LandingController::Params params = LandingController::Params::FromVector(c.x);
    LanderRollout r = FlyController(sim, params);
    ++summary.replays;
    if (summary.replays == 1 || r.landed) {
      summary.rollout = std::move(r);
      summary.params = params;
      summary.score = c.score;
    }
    if (summary.rollout.landed) break;
  }
  return summary;
}

}  // namespace cred
