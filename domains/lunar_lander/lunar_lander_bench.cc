// Lunar Lander speed: simulator steps per second, planner time per (θ, w),
// the work a plan does (search rollouts and steps, replays); and how far
// apart plans lie under the likelihood.
// Targets on the 2-core development machine: ≥ 50,000 steps/s, ≤ 100 ms per plan.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>
#include <memory>

#include "domains/lunar_lander/lander_simulator.h"
#include "domains/lunar_lander/landing_planner.h"
#include "domains/lunar_lander/lunar_lander_domain.h"
#include "common/splitmix.h"

namespace cred {
namespace {

// Episodes of a hovering controller (the planner's typical load: airborne,
// both engines working) in strong wind, restarted when one ends.
// Arguments: velocity and position iterations (Gymnasium's 180/60, the
// planner's search model, and the cheaper search tried on 24 December).
void BM_SimulatorSteps(benchmark::State& state) {
  LunarLanderSimulator::Options options;
  options.wind_power = 15.0;
  options.velocity_iterations = static_cast<int>(state.range(0));
  options.position_iterations = static_cast<int>(state.range(1));
  auto sim = std::make_unique<LunarLanderSimulator>(options);
  int64_t steps = 0;
  for (auto _ : state) {
    if (sim->done()) {
      ++options.seed;
      sim = std::make_unique<LunarLanderSimulator>(options);
    }
    LanderAction a;
    a.main = 3.0 * (-1.0 - sim->velocity().y());
    a.lateral = sim->angle() > 0.05 ? 1.0 : (sim->angle() < -0.05 ? -1.0 : 0.0);
    benchmark::DoNotOptimize(sim->Step(a).reward);
    ++steps;
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorSteps)
    ->Args({LanderConstants::kVelocityIterations, LanderConstants::kPositionIterations})
    ->Args({LandingPlanner::Options().search_velocity_iterations, LandingPlanner::Options().search_position_iterations})
    ->Args({4, 2});

// Plan time per (θ, w) with the default planner, cycling through 16 fixed
// (wind power, w) pairs so no single easy case is timed.
void BM_Plan(benchmark::State& state) {
  static const LunarLanderDomain domain{LunarLanderDomain::Options{}};
  std::vector<std::shared_ptr<const Environment>> envs;
  std::vector<Eigen::VectorXd> weights;
  for (int i = 0; i < 16; ++i) {
    envs.push_back(domain.MakeEnvironment(Eigen::VectorXd::Constant(1, 1.0 + 19.0 * i / 15)));
    const double a = 2.399963 * i;  // golden angle: spread around the circle
    weights.push_back(Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  size_t i = 0;
  int landed = 0;
  for (auto _ : state) {
    const Trajectory t = domain.Plan(*envs[i % 16], weights[(i * 7) % 16]);
    landed += t.reached_goal;
    ++i;
  }
  state.counters["landed"] = static_cast<double>(landed) / std::max<size_t>(i, 1);
}
// A multiple of the 16 cases, so every run averages the same plans.
BENCHMARK(BM_Plan)->Iterations(32)->Unit(benchmark::kMillisecond);

// How far apart plans lie under the likelihood, which likelihood_beta
// scales (as navigation_bench's median_abs_wdphi): 40 plans for
// seeded random unit w in the default wind and in 4 random wind powers, each
// consecutive pair scored with a third random unit w; the median |wᵀΔΦ|, and
// that times the domain's likelihood β.
void BM_PlanRewardGap(benchmark::State& state) {
  static const LunarLanderDomain domain{LunarLanderDomain::Options{}};
  SplitMix64 rng(2);
  const auto unit = [&rng] {
    const Eigen::Vector2d w(rng.Normal(), rng.Normal());
    return Eigen::VectorXd(w.normalized());
  };
  std::vector<double> gaps;
  for (auto _ : state) {
    for (int i = 0; i < 5; ++i) {
      Eigen::VectorXd theta = domain.default_theta();
      if (i > 0) theta[0] = 1.0 + 19.0 * rng.Uniform();
      const auto env = domain.MakeEnvironment(theta);
      Eigen::VectorXd previous;
      for (int j = 0; j < 40; ++j) {
        const Trajectory t = domain.Plan(*env, unit());
        if (j > 0) gaps.push_back(std::abs(unit().dot(t.features - previous)));
        previous = t.features;
      }
    }
  }
  std::sort(gaps.begin(), gaps.end());
  state.counters["median_abs_wdphi"] = gaps[gaps.size() / 2];
  state.counters["times_beta"] = gaps[gaps.size() / 2] * domain.likelihood_beta();
}
BENCHMARK(BM_PlanRewardGap)->Iterations(1)->Unit(benchmark::kMillisecond);

// The same 16 cases through the planner alone, counting its work: search
// rollouts and steps (cheap solver) and full-fidelity replays with their steps.
void BM_PlannerWork(benchmark::State& state) {
  const LandingPlanner planner{LandingPlanner::Options{}};
  size_t i = 0;
  double search_rollouts = 0, search_steps = 0, replays = 0, replay_steps = 0, iterations = 0;
  for (auto _ : state) {
    LunarLanderSimulator::Options sim;
    sim.wind_power = 1.0 + 19.0 * static_cast<double>(i % 16) / 15;
    const double a = 2.399963 * static_cast<double>((i * 7) % 16);
    const LandingPlanner::Summary s = planner.Plan(sim, Eigen::Vector2d(std::cos(a), std::sin(a)));
    search_rollouts += s.search_rollouts;
    search_steps += s.search_steps;
    replays += s.replays;
    replay_steps += s.rollout.steps;
    iterations += s.iterations;
    ++i;
  }
  const double n = static_cast<double>(std::max<size_t>(i, 1));
  state.counters["iterations"] = iterations / n;
  state.counters["search_rollouts"] = search_rollouts / n;
  state.counters["search_steps"] = search_steps / n;
  state.counters["replays"] = replays / n;
  state.counters["plan_steps"] = replay_steps / n;
}
BENCHMARK(BM_PlannerWork)->Iterations(32)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
