// Plan time per (θ, w): the route search plus the trajectory's features.
// Targets on the development machine: the default map under 1 ms,
// aguascalientes.osm.pbf under 5 ms, a 10,000-node synthetic city under 30 ms.
// Each map also reports the figures of Measure below. The Completions
// benchmarks time MBP's ε-greedy rollouts, whose random steps each need an
// exact best completion of the route (CompletionLoop).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "domains/navigation/navigation_domain.h"
#include "domains/navigation/simple_route_planner.h"
#include "common/splitmix.h"
#include "domains/navigation/synthetic_city.h"

namespace cred {
namespace {

// Once per map, before timing: over the same 16 (θ, w) as PlanLoop, the
// median and largest time of one plan (the exact search's time varies by
// orders of magnitude with w); and, when `routes` is set, over plans for 100
// seeded unit w in the default θ and in each of 4 random θ (500 plans), the
// median and longest route and the median |wᵀΔΦ| of consecutive pairs of
// those plans for a third random unit w (how far apart a query's two routes
// are in reward, in the length unit; DESIGN.md's β = 1 likelihood).
struct MapFigures {
  double median_plan_ms = 0.0, max_plan_ms = 0.0;
  double median_route_m = 0.0, max_route_m = 0.0, median_abs_reward_gap = 0.0;
};

Eigen::VectorXd RandomUnit(SplitMix64& rng, int d) {
  Eigen::VectorXd w(d);
  for (int c = 0; c < d; ++c) w[c] = rng.Normal();
  return w.normalized();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The wall time of one plan for each of `count` (θ, w) drawn from `seed`
// (uniform θ, random unit w), in milliseconds, in draw order.
std::vector<double> PlanTimesMs(const NavigationDomain& domain, uint64_t seed, int count) {
  SplitMix64 rng(seed);
  std::vector<double> ms;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd theta(domain.parameter_space().dim());
    for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
    const auto env = domain.MakeEnvironment(theta);
    const Eigen::VectorXd w = RandomUnit(rng, domain.feature_dim());
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(domain.Plan(*env, w).features.data());
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return ms;
}

MapFigures Measure(const NavigationDomain& domain, bool routes) {
  MapFigures f;
  {
    const std::vector<double> ms = PlanTimesMs(domain, 1, 16);  // PlanLoop's draws
    f.median_plan_ms = Median(ms);
    f.max_plan_ms = *std::max_element(ms.begin(), ms.end());
  }
  if (!routes) return f;
  SplitMix64 rng(2);
  std::vector<double> meters, gaps;
  for (int i = 0; i < 5; ++i) {
    Eigen::VectorXd theta = domain.default_theta();
    if (i > 0)
      for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
    const auto env = domain.MakeEnvironment(theta);
    Eigen::VectorXd previous;
    for (int j = 0; j < 100; ++j) {
      const Trajectory t = domain.Plan(*env, RandomUnit(rng, domain.feature_dim()));
      meters.push_back(t.features[0] * domain.length_unit_m());
      if (j > 0) gaps.push_back(std::abs(RandomUnit(rng, domain.feature_dim()).dot(t.features - previous)));
      previous = t.features;
    }
  }
  f.median_route_m = Median(meters);
  f.max_route_m = *std::max_element(meters.begin(), meters.end());
  f.median_abs_reward_gap = Median(gaps);
  return f;
}

// Cycles through a fixed set of random (θ, w) so no single easy case is timed.
void PlanLoop(benchmark::State& state, const NavigationDomain& domain, const MapFigures& figures) {
  SplitMix64 rng(1);
  std::vector<std::shared_ptr<const Environment>> envs;
  std::vector<Eigen::VectorXd> weights;
  for (int i = 0; i < 16; ++i) {
    Eigen::VectorXd theta(domain.parameter_space().dim());
    for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
    envs.push_back(domain.MakeEnvironment(theta));
    weights.push_back(RandomUnit(rng, domain.feature_dim()));
  }
  size_t i = 0;
  for (auto _ : state) {
    Trajectory t = domain.Plan(*envs[i % envs.size()], weights[i % weights.size()]);
    benchmark::DoNotOptimize(t.features.data());
    ++i;
  }
  state.counters["nodes"] = domain.graph().num_nodes();
  state.counters["edges"] = domain.graph().num_edges();
  state.counters["shortest_m"] = domain.length_scale_m();
  state.counters["max_length_m"] = domain.max_length_m();
  state.counters["median_plan_ms"] = figures.median_plan_ms;
  state.counters["max_plan_ms"] = figures.max_plan_ms;
  if (figures.median_route_m > 0.0) {
    state.counters["median_route_m"] = figures.median_route_m;
    state.counters["max_route_m"] = figures.max_route_m;
    state.counters["median_abs_wdphi"] = figures.median_abs_reward_gap;
  }
}

void BM_PlanDefaultMap(benchmark::State& state) {
  static const NavigationDomain domain(NavigationDomain::Options{});
  static const MapFigures figures = Measure(domain, true);
  PlanLoop(state, domain, figures);
}
BENCHMARK(BM_PlanDefaultMap)->Unit(benchmark::kMicrosecond);

// The domain on aguascalientes.osm.pbf (read from ../shared/), or nullptr
// with the benchmark skipped when the map is absent.
const NavigationDomain* Aguascalientes(benchmark::State& state) {
  const std::string path = std::string(CRED_SOURCE_DIR) + "/../shared/data/osm/aguascalientes.osm.pbf";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("map " + path + " is absent").c_str());
    return nullptr;
  }
  static const NavigationDomain domain([&] {
    NavigationDomain::Options options;
    options.map_path = path;
    return options;
  }());
  return &domain;
}

void BM_PlanAguascalientes(benchmark::State& state) {
  const NavigationDomain* domain = Aguascalientes(state);
  if (domain == nullptr) return;
  static const MapFigures figures = Measure(*domain, true);
  PlanLoop(state, *domain, figures);
}
BENCHMARK(BM_PlanAguascalientes)->Unit(benchmark::kMillisecond);

// The same map with other length bounds (the argument: max_length_factor in
// percent), for how the exact search's time grows with the slack.
void BM_PlanAguascalientesBound(benchmark::State& state) {
  const std::string path = std::string(CRED_SOURCE_DIR) + "/../shared/data/osm/aguascalientes.osm.pbf";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("map " + path + " is absent").c_str());
    return;
  }
  static const StreetGraph graph = LoadStreetGraph(path);
  static std::map<int64_t, std::pair<std::unique_ptr<NavigationDomain>, MapFigures>> domains;
  auto& [domain, figures] = domains[state.range(0)];
  if (!domain) {
    NavigationDomain::Options options;
    options.max_length_factor = state.range(0) / 100.0;
    domain = std::make_unique<NavigationDomain>(graph, options);
    figures = Measure(*domain, false);
  }
  PlanLoop(state, *domain, figures);
}
BENCHMARK(BM_PlanAguascalientesBound)->Arg(115)->Arg(125)->Arg(130)->Unit(benchmark::kMillisecond);

// MBP's rollouts: the plan for w, and after each random step (probability
// ε = 0.25, as NavigationDomain::EpsilonGreedyRollout) the best completion
// of the route so far. Over PlanLoop's 16 (θ, w) and 4 rollouts each (64
// rollouts an iteration): completions per rollout, their search nodes (the
// same on any machine) and the slowest single completion. With `prior_mean`,
// the 16 are instead the default θ and the w of an MBP session's first round
// on Aguascalientes (the belief prior's mean: near zero, the length weight
// slightly positive, so longer routes pay and the search must rule out many
// near-best ones), the hardest completions of MBP's first rounds there.
void CompletionLoop(benchmark::State& state, const NavigationDomain& domain, bool prior_mean = false) {
  const SimpleRoutePlanner planner(domain.graph(), domain.start_node(), domain.goal_node(), domain.max_length_m());
  SplitMix64 draws(1);  // PlanLoop's draws
  std::vector<std::vector<double>> rewards;
  for (int i = 0; i < 16; ++i) {
    Eigen::VectorXd theta(domain.parameter_space().dim());
    for (int k = 0; k < theta.size(); ++k) theta[k] = draws.Uniform();
    Eigen::VectorXd w = RandomUnit(draws, domain.feature_dim());
    if (prior_mean) {  // the default terrain set's 5 features
      theta = domain.default_theta();
      w = Eigen::VectorXd(5);
      w << 0.0214, 0.00062, -0.0254, -0.2291, 0.2033;
    }
    rewards.push_back(domain.EdgeRewards(*domain.MakeEnvironment(theta), w));
  }
  std::vector<std::vector<int>> plans;
  for (const std::vector<double>& r : rewards) plans.push_back(planner.Best(r).edges);
  double completions = 0, expansions = 0, max_ms = 0, rollouts = 0;
  for (auto _ : state) {
    for (size_t c = 0; c < rewards.size(); ++c) {
      for (uint64_t seed = 0; seed < 4; ++seed) {
        SplitMix64 rng(seed * 16 + c);
        std::vector<int> plan = plans[c], edges;
        while (edges.size() < plan.size()) {
          int e = plan[edges.size()];
          if (rng.Uniform() < 0.25) {
            const std::vector<int> next = planner.Continuations(edges);
            e = next[rng.Below(static_cast<int>(next.size()))];
          }
          edges.push_back(e);
          if (e == plan[edges.size() - 1]) continue;
          const auto t0 = std::chrono::steady_clock::now();
          const SimpleRoutePlanner::Route r = planner.BestCompletion(rewards[c], edges);
          max_ms = std::max(max_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
          plan = r.edges;
          ++completions;
          expansions += static_cast<double>(r.expansions);
        }
        ++rollouts;
      }
    }
  }
  state.counters["completions_per_rollout"] = completions / std::max(rollouts, 1.0);
  state.counters["search_nodes_per_completion"] = expansions / std::max(completions, 1.0);
  state.counters["max_completion_ms"] = max_ms;
}

void BM_CompletionsDefaultMap(benchmark::State& state) {
  static const NavigationDomain domain(NavigationDomain::Options{});
  CompletionLoop(state, domain);
}
BENCHMARK(BM_CompletionsDefaultMap)->Unit(benchmark::kMillisecond);

void BM_CompletionsAguascalientes(benchmark::State& state) {
  if (const NavigationDomain* domain = Aguascalientes(state)) CompletionLoop(state, *domain);
}
BENCHMARK(BM_CompletionsAguascalientes)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_CompletionsAguascalientesPriorMean(benchmark::State& state) {
  if (const NavigationDomain* domain = Aguascalientes(state)) CompletionLoop(state, *domain, true);
}
BENCHMARK(BM_CompletionsAguascalientesPriorMean)->Iterations(1)->Unit(benchmark::kMillisecond);

// The 10,000-intersection grid city, corner to corner (L₀ 17.9 km), with
// routes up to L₀ + max_detour_m (the default 1 km) or, for a negative
// max_detour_m, up to 1.2 × L₀ alone (3.6 km of detour).
const NavigationDomain& SyntheticCity10k(double max_detour_m = NavigationDomain::Options{}.max_detour_m) {
  static const StreetGraph graph = [] {
    SyntheticCityOptions city;
    city.blocks = 99;  // 100 × 100 = 10,000 intersections
    city.missing_street_fraction = 0.0;
    return MakeSyntheticCity(city);
  }();
  static std::map<double, std::unique_ptr<NavigationDomain>> domains;
  std::unique_ptr<NavigationDomain>& domain = domains[max_detour_m];
  if (!domain) {
    NavigationDomain::Options options;
    options.max_detour_m = max_detour_m < 0 ? 1e7 : max_detour_m;
    domain = std::make_unique<NavigationDomain>(graph, options);
  }
  return *domain;
}

void BM_PlanSyntheticCity10k(benchmark::State& state) {
  const NavigationDomain& domain = SyntheticCity10k();
  // No route figures: 500 more plans would take too long here.
  static const MapFigures figures = Measure(domain, false);
  PlanLoop(state, domain, figures);
}
BENCHMARK(BM_PlanSyntheticCity10k)->Unit(benchmark::kMillisecond);

// One of PlanLoop's 16 (θ, w) on the city (the first argument: its index),
// to see which cases dominate the mean; the planner's search nodes as a
// counter. The second argument is max_detour_m, −1 for none (1.2 × L₀ alone).
void BM_PlanSyntheticCity10kCase(benchmark::State& state) {
  const NavigationDomain& domain = SyntheticCity10k(static_cast<double>(state.range(1)));
  SplitMix64 rng(1);  // PlanLoop's draws
  std::shared_ptr<const Environment> env;
  Eigen::VectorXd w;
  for (int i = 0; i <= state.range(0); ++i) {
    Eigen::VectorXd theta(domain.parameter_space().dim());
    for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
    env = domain.MakeEnvironment(theta);
    w = RandomUnit(rng, domain.feature_dim());
  }
  const std::vector<double> rewards = domain.EdgeRewards(*env, w);
  const SimpleRoutePlanner planner(domain.graph(), domain.start_node(), domain.goal_node(), domain.max_length_m());
  int64_t expansions = 0;
  for (auto _ : state) expansions = planner.Best(rewards).expansions;
  state.counters["expansions"] = static_cast<double>(expansions);
}
// The tail of the city's plan times at the default bound: one plan each for
// 1000 seeded (θ, w) other than PlanLoop's (about 10 s here), as counters.
void BM_PlanSyntheticCity10kTail(benchmark::State& state) {
  const NavigationDomain& domain = SyntheticCity10k();
  std::vector<double> ms;
  for (auto _ : state) ms = PlanTimesMs(domain, 2, 1000);
  std::sort(ms.begin(), ms.end());
  double sum = 0.0;
  for (double m : ms) sum += m;
  state.counters["mean_ms"] = sum / static_cast<double>(ms.size());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p99_ms"] = ms[ms.size() * 99 / 100];
  state.counters["max_ms"] = ms.back();
}
BENCHMARK(BM_PlanSyntheticCity10kTail)->Iterations(1)->Unit(benchmark::kSecond);

BENCHMARK(BM_PlanSyntheticCity10kCase)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 15, 1), {1000, -1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
