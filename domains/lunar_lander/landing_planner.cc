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

struct Candidate {
  Eigen::Vector4d x;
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
  CRED_CHECK_ARG(o.search_velocity_iterations >= 1 && o.search_position_iterations >= 1,
                 "search solver iterations must be >= 1");
  CRED_CHECK_ARG(o.replay_candidates >= 1, "replay_candidates = " << o.replay_candidates << " must be >= 1");
  CRED_CHECK_ARG(std::isfinite(o.failure_penalty) && o.failure_penalty >= 0.0,
                 "failure_penalty = " << o.failure_penalty << " must be >= 0");
}

LandingPlanner::Summary LandingPlanner::Plan(const LunarLanderSimulator::Options& sim,
                                             const Eigen::Vector2d& w) const {
  CRED_CHECK_ARG(w.allFinite(), "w = [" << w.transpose() << "] is not finite");
  const Options& o = options_;
  const Eigen::Vector4d lo = LandingController::LowerBounds(), hi = LandingController::UpperBounds();
  LunarLanderSimulator::Options search = sim;
  search.velocity_iterations = o.search_velocity_iterations;
  search.position_iterations = o.search_position_iterations;
  LanderRolloutOptions search_rollout;
  search_rollout.stop_at_touchdown = true;
  search_rollout.record_path = false;

  Summary summary;
  auto evaluate = [&](const Eigen::Vector4d& x) {
    const LanderRollout r = FlyController(search, LandingController::Params::FromVector(x), search_rollout);
    ++summary.search_rollouts;
    summary.search_steps += r.steps;
    Candidate c{x, w.dot(r.features), r.soft_touchdown};
    if (!c.landed) c.score -= o.failure_penalty + std::abs(r.final_offset) + r.touchdown_velocity.norm();
    return c;
  };

  // Warm start: lean to the side and speed w favours, from a middling profile.
  const double norm = w.norm();
  const Eigen::Vector2d u = norm > 1e-12 ? Eigen::Vector2d(w / norm) : Eigen::Vector2d::Zero();
  Eigen::Vector4d mean(4.5 * u[1], 6.0, 1.2 + 0.8 * u[0], 0.35 + 0.25 * u[0]);
  mean = mean.cwiseMax(lo).cwiseMin(hi);
  Eigen::Vector4d sigma = (hi - lo) / 4.0;
  const Eigen::Vector4d sigma_floor = (hi - lo) * 0.01;

  std::vector<Candidate> history;
  std::vector<double> best_by_iteration;
  double best = -std::numeric_limits<double>::infinity();
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<Candidate> population;
    for (int k = 0; k < o.population; ++k) {
      Eigen::Vector4d x = mean;
      if (k > 0 || it > 0) {  // the first iteration tries the warm start itself
        const uint64_t s = DeriveSeed(DeriveSeed(o.seed, static_cast<uint64_t>(it)), static_cast<uint64_t>(k));
        for (int j = 0; j < 4; ++j)
          x[j] += sigma[j] * Normal(DeriveSeed(s, 2 * j), DeriveSeed(s, 2 * j + 1));
        x = x.cwiseMax(lo).cwiseMin(hi);
      }
      population.push_back(evaluate(x));
    }
    std::sort(population.begin(), population.end(),
              [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    mean.setZero();
    for (int e = 0; e < o.elites; ++e) mean += population[e].x / o.elites;
    Eigen::Vector4d var = Eigen::Vector4d::Zero();
    for (int e = 0; e < o.elites; ++e) var += (population[e].x - mean).cwiseAbs2() / o.elites;
    sigma = var.cwiseSqrt().cwiseMax(sigma_floor);
    history.insert(history.end(), population.begin(), population.end());
    best = std::max(best, population.front().score);
    best_by_iteration.push_back(best);
    summary.iterations = it + 1;
    if (it >= 2 && best - best_by_iteration[it - 2] < o.tolerance) break;
  }

  // Replay the best distinct candidates (landed ones first) at full fidelity.
  std::stable_sort(history.begin(), history.end(), [](const Candidate& a, const Candidate& b) {
    if (a.landed != b.landed) return a.landed;
    return a.score > b.score;
  });
  std::vector<Eigen::Vector4d> replayed;
  for (const Candidate& c : history) {
    if (static_cast<int>(replayed.size()) >= o.replay_candidates) break;
    if (std::any_of(replayed.begin(), replayed.end(), [&](const Eigen::Vector4d& x) { return (x - c.x).norm() < 1e-9; }))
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
