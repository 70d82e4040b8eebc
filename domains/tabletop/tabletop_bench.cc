// Tabletop domain benchmarks: the time of one CHOMP plan per (θ, w) target —
// a CRED round plans ~300 of them, so ≤ 50 ms each is the budget — and of
// building an environment (VAE decode, MJCF, MuJoCo load).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "common/splitmix.h"
#include "domains/tabletop/tabletop_domain.h"

namespace cred {
namespace {

const TabletopDomain& Domain() {
  static const TabletopDomain domain{TabletopDomain::Options{}};
  return domain;
}

// Unit w spread over the sphere (seeded), as a belief's samples are.
std::vector<Eigen::VectorXd> Weights(int count) {
  SplitMix64 rng(5);
  std::vector<Eigen::VectorXd> ws;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd w(4);
    for (int c = 0; c < 4; ++c) w[c] = rng.Normal();
    ws.push_back(w.normalized());
  }
  return ws;
}

// θ: the default and seeded draws from the VAE's prior, clipped to the box.
std::vector<Eigen::VectorXd> Thetas(int count) {
  SplitMix64 rng(9);
  std::vector<Eigen::VectorXd> thetas = {Domain().default_theta()};
  while (static_cast<int>(thetas.size()) < count) {
    Eigen::VectorXd z(20);
    for (int k = 0; k < 20; ++k) z[k] = std::clamp(rng.Normal(), -3.0, 3.0);
    thetas.push_back(z);
  }
  return thetas;
}

void BM_PlanPerTarget(benchmark::State& state) {
  const TabletopDomain& d = Domain();
  std::vector<std::shared_ptr<const Environment>> envs;
  for (const Eigen::VectorXd& theta : Thetas(4)) envs.push_back(d.MakeEnvironment(theta));
  const std::vector<Eigen::VectorXd> ws = Weights(16);
  size_t i = 0;
  int reached = 0, plans = 0;
  for (auto _ : state) {
    const Trajectory t = d.Plan(*envs[i % envs.size()], ws[(i / envs.size()) % ws.size()]);
    benchmark::DoNotOptimize(t.features.data());
    reached += t.reached_goal;
    ++plans;
    ++i;
  }
  state.counters["reached_goal"] = static_cast<double>(reached) / plans;
}
BENCHMARK(BM_PlanPerTarget)->Unit(benchmark::kMillisecond);

void BM_MakeEnvironment(benchmark::State& state) {
  const TabletopDomain& d = Domain();
  const std::vector<Eigen::VectorXd> thetas = Thetas(8);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(d.MakeEnvironment(thetas[i++ % thetas.size()]).get());
}
BENCHMARK(BM_MakeEnvironment)->Unit(benchmark::kMillisecond);

void BM_RandomRollout(benchmark::State& state) {
  const TabletopDomain& d = Domain();
  const auto env = d.MakeEnvironment(d.default_theta());
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(d.RandomRollouts(*env, 1, seed++)[0].features.data());
}
BENCHMARK(BM_RandomRollout)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
