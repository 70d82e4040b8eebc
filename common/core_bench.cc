// Benchmarks of the algorithm core at the sizes of a CRED round: one belief
// update, the scoring of every pair of counterfactual trajectories, and one
// environment-design step of Bayesian optimisation.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <thread>

#include "common/bayesian_optimization.h"
#include "common/belief.h"
#include "common/diversity.h"
#include "common/information_gain.h"
#include "common/parallel_for.h"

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

// All 44,850 pairs of 300 trajectories under S = 1000 samples, with rewards
// spread over a few units (Arg 1: all in band 0) and over thousands (Arg 5000:
// many bands, most pairs decided); the two should cost about the same.
void BM_PairwiseInformationGainSpread(benchmark::State& state) {
  const Eigen::MatrixXd rewards =
      RewardMatrix(RandomMatrix(1000, 5, 0.4, 2), RandomMatrix(300, 5, 1.0, 3)) *
      static_cast<double>(state.range(0));
  for (auto _ : state) {
    Eigen::MatrixXd pairwise = PairwiseInformationGain(rewards);
    benchmark::DoNotOptimize(pairwise.data());
  }
}
BENCHMARK(BM_PairwiseInformationGainSpread)->Arg(1)->Arg(5000)->Unit(benchmark::kMillisecond);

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

// Cost of one environment-design step: a guided Suggest after 30 observations
// in 6 dimensions, including the GP fit with restarts that every step pays.
namespace cred {
namespace {

// Hartmann-6 (negated, to be maximised): a standard 6-D test function on [0,1]^6.
double NegatedHartmann6(const Eigen::VectorXd& x) {
  static const double alpha[4] = {1.0, 1.2, 3.0, 3.2};
  static const double A[4][6] = {{10, 3, 17, 3.5, 1.7, 8},
                                 {0.05, 10, 17, 0.1, 8, 14},
                                 {3, 3.5, 1.7, 10, 17, 8},
                                 {17, 8, 0.05, 10, 0.1, 14}};
  static const double P[4][6] = {{0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886},
                                 {0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991},
                                 {0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650},
                                 {0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381}};
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    double inner = 0.0;
    for (int j = 0; j < 6; ++j) inner += A[i][j] * (x[j] - P[i][j]) * (x[j] - P[i][j]);
    sum += alpha[i] * std::exp(-inner);
  }
  return sum;
}

// An optimiser over the 6-D unit cube with the observations a run would have
// after n steps of its own on the negated Hartmann function.
BayesianOptimizer HartmannOptimizerAfter(int n) {
  const int d = 6;
  BayesianOptimizer::Options options;
  options.seed = 3;
  BayesianOptimizer bo(Eigen::VectorXd::Zero(d), Eigen::VectorXd::Ones(d), options);
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd theta = bo.Suggest();
    bo.Register(theta, NegatedHartmann6(theta));
  }
  return bo;
}

void BM_BayesianOptimizationSuggest(benchmark::State& state) {
  BayesianOptimizer bo = HartmannOptimizerAfter(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(bo.Suggest());
  }
  state.counters["gp_iterations"] = bo.summary().last_fit.iterations;
  state.counters["fallbacks"] = bo.summary().fallback_suggestions;
}
// A fixed count: each Suggest advances the generator, so every run times the same 200.
BENCHMARK(BM_BayesianOptimizationSuggest)->Arg(30)->Iterations(200)->Unit(benchmark::kMillisecond);

// A kriging-believer batch of q after the same 30 observations: one fit and
// one prediction at the candidates, then per further point a belief
// (GaussianProcess::Believe) and a maximisation. s_per_point against
// BM_BayesianOptimizationSuggest is what a batch saves per environment.
void BM_BayesianOptimizationSuggestBatch(benchmark::State& state) {
  const int q = static_cast<int>(state.range(0));
  BayesianOptimizer bo = HartmannOptimizerAfter(30);
  for (auto _ : state) {
    benchmark::DoNotOptimize(bo.SuggestBatch(q));
  }
  state.counters["s_per_point"] =
      benchmark::Counter(q, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["fallbacks"] = bo.summary().fallback_suggestions;
}
BENCHMARK(BM_BayesianOptimizationSuggestBatch)->Arg(8)->Arg(16)->Iterations(25)->Unit(benchmark::kMillisecond);

// A burst of parallel work after the process sat idle, as the designer's
// GP prediction at a batch's first point after waiting for the batch's
// plans: two tasks of about 1 ms of one core each, on ParallelFor's pool
// (argument 1), on a thread started for the second task as ParallelFor did
// before the pool (argument 2), and both on the caller (argument 0, the
// baseline). Where the kernel places a new or woken thread on its waker's
// CPU, a started thread is no faster than the baseline.
double Spin(int64_t iterations) {
  double x = 0.0;
  for (int64_t i = 0; i < iterations; ++i) x += 1.0 / (1.0 + static_cast<double>(i));
  return x;
}

int64_t IterationsPerMillisecond() {
  static const int64_t per_ms = [] {
    const int64_t n = 1 << 22;
    double best_ms = 1e9;
    for (int k = 0; k < 5; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(Spin(n));
      best_ms = std::min(
          best_ms,
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return static_cast<int64_t>(static_cast<double>(n) / best_ms);
  }();
  return per_ms;
}

void BM_ParallelBurstAfterIdle(benchmark::State& state) {
  const int64_t iterations = IterationsPerMillisecond();
  std::vector<double> out(2);
  for (auto _ : state) {
    state.PauseTiming();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    state.ResumeTiming();
    switch (state.range(0)) {
      case 0:
        out[0] = Spin(iterations);
        out[1] = Spin(iterations);
        break;
      case 1:
        ParallelFor(2, 2, [&](int t) { out[t] = Spin(iterations); });
        break;
      default: {
        std::thread helper([&] { out[1] = Spin(iterations); });
        out[0] = Spin(iterations);
        helper.join();
      }
    }
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_ParallelBurstAfterIdle)
    ->DenseRange(0, 2)
    ->Iterations(100)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
