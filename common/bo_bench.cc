// Cost of one environment-design step: a guided Suggest after 30 observations
// in 6 dimensions, including the GP fit with restarts that every step pays.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "common/bayesian_optimization.h"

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

void BM_BayesianOptimizationSuggest(benchmark::State& state) {
  const int d = 6;
  const int n = static_cast<int>(state.range(0));
  BayesianOptimizer::Options options;
  options.seed = 3;
  BayesianOptimizer bo(Eigen::VectorXd::Zero(d), Eigen::VectorXd::Ones(d), options);
  // The observations a run would have after n steps of its own.
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd theta = bo.Suggest();
    bo.Register(theta, NegatedHartmann6(theta));
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(bo.Suggest());
  }
  state.counters["gp_iterations"] = bo.summary().last_fit.iterations;
  state.counters["fallbacks"] = bo.summary().fallback_suggestions;
}
BENCHMARK(BM_BayesianOptimizationSuggest)->Arg(30)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
