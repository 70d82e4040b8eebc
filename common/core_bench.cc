// Benchmarks of the belief core: one belief update and the scoring of every
// pair of counterfactual trajectories, at the sizes of a CRED round.

#include <benchmark/benchmark.h>

#include <random>

#include "common/belief.h"
#include "common/diversity.h"
#include "common/information_gain.h"

namespace cred {
namespace {

Eigen::MatrixXd RandomMatrix(int rows, int cols, double scale, uint64_t seed) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> normal(0.0, scale);
  return Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return normal(engine); });
}

std::vector<Preference> NoiselessAnswers(int count, int dim, uint64_t seed) {
  const Eigen::VectorXd w = RandomMatrix(dim, 1, 1.0, seed).col(0).normalized();
  const Eigen::MatrixXd a = RandomMatrix(count, dim, 1.0, seed + 1);
  const Eigen::MatrixXd b = RandomMatrix(count, dim, 1.0, seed + 2);
  std::vector<Preference> preferences;
  for (int k = 0; k < count; ++k) {
    Preference p{a.row(k).transpose(), b.row(k).transpose(), Answer::kA};
    if (w.dot(p.phi_a - p.phi_b) < 0.0) p.answer = Answer::kB;
    preferences.push_back(p);
  }
  return preferences;
}

// One Sample with default options (S = 1000, burn-in 1000, thin 10) after 30
// answers in d = 5: the belief sampler's work per round.
void BM_BeliefUpdate(benchmark::State& state) {
  const auto preferences = NoiselessAnswers(30, 5, 1);
  const BeliefSampler sampler;
  for (auto _ : state) {
    Belief belief = sampler.Sample(5, preferences);
    benchmark::DoNotOptimize(belief.samples.data());
  }
}
BENCHMARK(BM_BeliefUpdate)->Unit(benchmark::kMillisecond);

// All 45 pairs of 10 trajectories under S = 1000 samples (reward matrix given).
void BM_PairwiseInformationGain(benchmark::State& state) {
  const Eigen::MatrixXd rewards =
      RewardMatrix(RandomMatrix(1000, 5, 0.4, 2), RandomMatrix(10, 5, 1.0, 3));
  for (auto _ : state) {
    Eigen::MatrixXd pairwise = PairwiseInformationGain(rewards);
    benchmark::DoNotOptimize(pairwise.data());
  }
}
BENCHMARK(BM_PairwiseInformationGain)->Unit(benchmark::kMicrosecond);

// The designer's whole scoring step: reward matrix, all pairs, best pair.
void BM_ScoreCounterfactualPairs(benchmark::State& state) {
  const Eigen::MatrixXd samples = RandomMatrix(1000, 5, 0.4, 4);
  const Eigen::MatrixXd features = RandomMatrix(10, 5, 1.0, 5);
  for (auto _ : state) {
    BestPair best = MostInformativePair(PairwiseInformationGain(RewardMatrix(samples, features)));
    benchmark::DoNotOptimize(best);
  }
}
BENCHMARK(BM_ScoreCounterfactualPairs)->Unit(benchmark::kMicrosecond);

// Keeping M = 10 diverse weights of N = 1000 samples.
void BM_SelectDiverseWeights(benchmark::State& state) {
  const Eigen::MatrixXd samples = RandomMatrix(1000, 5, 0.4, 6);
  for (auto _ : state) {
    std::vector<int> kept = SelectDiverseWeights(samples, 10);
    benchmark::DoNotOptimize(kept.data());
  }
}
BENCHMARK(BM_SelectDiverseWeights)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
