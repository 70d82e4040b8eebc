// Plan time per (θ, w): value iteration plus route extraction and features.
// Targets on the development machine: the default map under 1 ms,
// aguascalientes.osm.pbf under 5 ms, a 10,000-node synthetic city under 30 ms.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <string>

#include "domains/navigation/navigation_domain.h"
#include "common/splitmix.h"
#include "domains/navigation/synthetic_city.h"

namespace cred {
namespace {

// Cycles through a fixed set of random (θ, w) so no single easy case is timed.
void PlanLoop(benchmark::State& state, const NavigationDomain& domain) {
  SplitMix64 rng(1);
  std::vector<std::shared_ptr<const Environment>> envs;
  std::vector<Eigen::VectorXd> weights;
  for (int i = 0; i < 16; ++i) {
    Eigen::VectorXd theta(domain.parameter_space().dim());
    for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
    envs.push_back(domain.MakeEnvironment(theta));
    Eigen::VectorXd w(domain.feature_dim());
    for (int c = 0; c < w.size(); ++c) w[c] = rng.Normal();
    weights.push_back(w.normalized());
  }
  size_t i = 0;
  for (auto _ : state) {
    Trajectory t = domain.Plan(*envs[i % envs.size()], weights[i % weights.size()]);
    benchmark::DoNotOptimize(t.features.data());
    ++i;
  }
  state.counters["nodes"] = domain.graph().num_nodes();
  state.counters["edges"] = domain.graph().num_edges();
  state.counters["horizon"] = domain.horizon();
}

void BM_PlanDefaultMap(benchmark::State& state) {
  static const NavigationDomain domain(NavigationDomain::Options{});
  PlanLoop(state, domain);
}
BENCHMARK(BM_PlanDefaultMap)->Unit(benchmark::kMicrosecond);

void BM_PlanAguascalientes(benchmark::State& state) {
  const std::string path = std::string(CRED_SOURCE_DIR) + "/../shared/data/osm/aguascalientes.osm.pbf";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("map " + path + " is absent").c_str());
    return;
  }
  static const NavigationDomain domain([&] {
    NavigationDomain::Options options;
    options.map_path = path;
    return options;
  }());
  PlanLoop(state, domain);
}
BENCHMARK(BM_PlanAguascalientes)->Unit(benchmark::kMillisecond);

void BM_PlanSyntheticCity10k(benchmark::State& state) {
  static const NavigationDomain domain(
      [] {
        SyntheticCityOptions city;
        city.blocks = 99;  // 100 × 100 = 10,000 intersections
        city.missing_street_fraction = 0.0;
        return MakeSyntheticCity(city);
      }(),
      NavigationDomain::Options{});
  PlanLoop(state, domain);
}
BENCHMARK(BM_PlanSyntheticCity10k)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
