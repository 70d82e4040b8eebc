#include "common/bayesian_optimization.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "common/check.h"

namespace cred {
namespace {

// Standard Branin on [−5, 10] × [0, 15]; global minimum 0.397887.
double Branin(const Eigen::VectorXd& x) {
  const double b = 5.1 / (4.0 * M_PI * M_PI);
  const double c = 5.0 / M_PI;
  const double t = 1.0 / (8.0 * M_PI);
  const double q = x[1] - b * x[0] * x[0] + c * x[0] - 6.0;
  return q * q + 10.0 * (1.0 - t) * std::cos(x[0]) + 10.0;
}

const Eigen::Vector2d kBraninLower(-5.0, 0.0);
const Eigen::Vector2d kBraninUpper(10.0, 15.0);

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The best −Branin of `budget` uniform random points (the baseline).
double RandomSearchBest(std::uint64_t seed, int budget) {
  std::mt19937_64 rng(1000 + seed);
  std::uniform_real_distribution<double> u1(-5.0, 10.0), u2(0.0, 15.0);
  double best = -INFINITY;
  for (int i = 0; i < budget; ++i) best = std::max(best, -Branin(Eigen::Vector2d(u1(rng), u2(rng))));
  return best;
}

TEST(BayesianOptimizerTest, BeatsRandomSearchOnBranin) {
  const int budget = 30;
  std::vector<double> bo_best, random_best;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    BayesianOptimizer::Options options;
    options.seed = seed;
    BayesianOptimizer bo(kBraninLower, kBraninUpper, options);
    for (int i = 0; i < budget; ++i) {
      const Eigen::VectorXd theta = bo.Suggest();
      bo.Register(theta, -Branin(theta));  // BO maximises
    }
    EXPECT_EQ(bo.summary().guided_suggestions, budget - options.init_points);
    EXPECT_EQ(bo.summary().fallback_suggestions, 0);
    bo_best.push_back(bo.Best().value);
    random_best.push_back(RandomSearchBest(seed, budget));
  }
  const double bo_median = Median(bo_best);
  const double random_median = Median(random_best);
  RecordProperty("bo_median_best_branin", std::to_string(-bo_median));
  RecordProperty("random_median_best_branin", std::to_string(-random_median));
  EXPECT_GT(bo_median, random_median)
      << "median best Branin: BO " << -bo_median << ", random " << -random_median;
}

// The kriging believer: a batch of q is q distinct points, deterministic,
// its first the point Suggest would give; on Branin, 5 steps of q = 5 find
// about what 25 sequential steps find, and beat random search.
TEST(BayesianOptimizerTest, BatchesOfTheKrigingBelieverSpreadOutAndStillOptimise) {
  const int budget = 30;
  std::vector<double> batch_best, random_best;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    BayesianOptimizer::Options options;
    options.seed = seed;
    BayesianOptimizer bo(kBraninLower, kBraninUpper, options);
    BayesianOptimizer twin(kBraninLower, kBraninUpper, options);
    BayesianOptimizer single(kBraninLower, kBraninUpper, options);
    for (int i = 0; i < options.init_points; ++i) {
      const Eigen::VectorXd theta = bo.Suggest();
      EXPECT_EQ(twin.Suggest(), theta);
      EXPECT_EQ(single.Suggest(), theta);
      bo.Register(theta, -Branin(theta));
      twin.Register(theta, -Branin(theta));
      single.Register(theta, -Branin(theta));
    }
    EXPECT_EQ(single.Suggest(), bo.SuggestBatch(1)[0]);  // q = 1 is Suggest
    bo = BayesianOptimizer(kBraninLower, kBraninUpper, options);
    for (int i = 0; i < budget;) {
      const int q = i < options.init_points ? options.init_points : 5;
      const std::vector<Eigen::VectorXd> batch = bo.SuggestBatch(q);
      ASSERT_EQ(static_cast<int>(batch.size()), q);
      if (i >= options.init_points) {
        EXPECT_EQ(twin.SuggestBatch(q), batch);  // deterministic
        for (int a = 0; a < q; ++a) {
          for (int b = a + 1; b < q; ++b) {
            EXPECT_GT((batch[a] - batch[b]).norm(), 1e-3) << "batch points " << a << ", " << b;
          }
        }
      }
      for (const Eigen::VectorXd& theta : batch) {
        bo.Register(theta, -Branin(theta));
        if (i >= options.init_points) twin.Register(theta, -Branin(theta));
      }
      EXPECT_EQ(bo.num_observations(), i + q);  // the beliefs were dropped
      i += q;
    }
    batch_best.push_back(bo.Best().value);
    random_best.push_back(RandomSearchBest(seed, budget));
  }
  EXPECT_GT(Median(batch_best), Median(random_best))
      << "median best Branin: batch BO " << -Median(batch_best) << ", random "
      << -Median(random_best);
  EXPECT_THROW(BayesianOptimizer(kBraninLower, kBraninUpper).SuggestBatch(0), InvalidArgument);
}

// Candidates drawn ahead (while a batch is evaluated) give the suggestions
// drawn at the time would; one drawn before a random suggestion moved the
// generator is not used.
TEST(BayesianOptimizerTest, PreparedCandidatesGiveTheSameSuggestions) {
  BayesianOptimizer::Options options;
  options.seed = 11;
  BayesianOptimizer plain(kBraninLower, kBraninUpper, options);
  BayesianOptimizer ahead(kBraninLower, kBraninUpper, options);
  for (int step = 0; step < 6; ++step) {
    SCOPED_TRACE("step " + std::to_string(step));
    // Prepared before the random points of steps 0 and 1 (all 7 random:
    // a batch counts only registered points towards the initial design),
    // which move the generator: the first guided suggestion (step 2) must
    // draw its own. From step 3 on, prepared between batches, as the query
    // generator does.
    if (step == 0 || step >= 3) ahead.PrepareNextSuggestion();
    const std::vector<Eigen::VectorXd> a = plain.SuggestBatch(step == 0 ? 4 : 3);
    const std::vector<Eigen::VectorXd> b = ahead.SuggestBatch(step == 0 ? 4 : 3);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i], b[i]) << "point " << i;
      plain.Register(a[i], -Branin(a[i]));
      ahead.Register(b[i], -Branin(b[i]));
    }
    // The same GP seed: the fit's restarts start where they would have.
    EXPECT_EQ(plain.summary().last_fit.iterations, ahead.summary().last_fit.iterations);
    EXPECT_EQ(plain.summary().last_fit.log_marginal_likelihood,
              ahead.summary().last_fit.log_marginal_likelihood);
    EXPECT_EQ(plain.summary().last_acquisition, ahead.summary().last_acquisition);
  }
  EXPECT_EQ(plain.summary().guided_suggestions, ahead.summary().guided_suggestions);
  EXPECT_GT(ahead.summary().guided_suggestions, 10);
}

TEST(BayesianOptimizerTest, InitialPointsCanBeEvaluatedInParallel) {
  BayesianOptimizer::Options options;
  options.init_points = 5;
  BayesianOptimizer bo(kBraninLower, kBraninUpper, options);
  // All five initial suggestions are handed out before any value comes back.
  std::vector<Eigen::VectorXd> in_flight;
  for (int i = 0; i < 5; ++i) in_flight.push_back(bo.Suggest());
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE((in_flight[i].array() >= kBraninLower.array()).all());
    EXPECT_TRUE((in_flight[i].array() <= kBraninUpper.array()).all());
    for (int j = 0; j < i; ++j) EXPECT_NE(in_flight[i], in_flight[j]);
  }
  EXPECT_EQ(bo.summary().random_suggestions, 5);
  // Registered in any order; then the GP guides.
  for (int i = 4; i >= 0; --i) bo.Register(in_flight[i], -Branin(in_flight[i]));
  EXPECT_EQ(bo.num_observations(), 5);
  const Eigen::VectorXd guided = bo.Suggest();
  EXPECT_EQ(bo.summary().guided_suggestions, 1);
  EXPECT_TRUE((guided.array() >= kBraninLower.array()).all());
  EXPECT_TRUE((guided.array() <= kBraninUpper.array()).all());
  EXPECT_EQ(bo.summary().last_fit.runs, 1 + options.gp.n_restarts);
}

TEST(BayesianOptimizerTest, IsDeterministicForASeed) {
  BayesianOptimizer::Options options;
  options.seed = 7;
  BayesianOptimizer a(kBraninLower, kBraninUpper, options);
  BayesianOptimizer b(kBraninLower, kBraninUpper, options);
  for (int i = 0; i < 8; ++i) {
    const Eigen::VectorXd ta = a.Suggest();
    const Eigen::VectorXd tb = b.Suggest();
    ASSERT_EQ(ta, tb) << "suggestion " << i;
    a.Register(ta, -Branin(ta));
    b.Register(tb, -Branin(tb));
  }
  options.seed = 8;
  BayesianOptimizer c(kBraninLower, kBraninUpper, options);
  EXPECT_NE(c.Suggest(), BayesianOptimizer(kBraninLower, kBraninUpper).Suggest());
}

// A batch whose evaluation throws part-way (on_each) leaves no beliefs
// behind: the optimiser goes on as one that never started that batch.
TEST(BayesianOptimizerTest, ABatchThatThrowsLeavesNoBeliefs) {
  BayesianOptimizer::Options options;
  options.seed = 4;
  BayesianOptimizer bo(kBraninLower, kBraninUpper, options);
  for (int i = 0; i < 8; ++i) {
    const Eigen::VectorXd theta = bo.Suggest();
    bo.Register(theta, -Branin(theta));
  }
  BayesianOptimizer twin = bo;
  int seen = 0;
  EXPECT_THROW(bo.SuggestBatch(6,
                               [&](const Eigen::VectorXd&) {
                                 if (++seen == 3) throw std::runtime_error("planner failed");
                               }),
               std::runtime_error);
  EXPECT_EQ(seen, 3);
  EXPECT_EQ(bo.num_observations(), 8);
  EXPECT_EQ(bo.observations().back().theta, twin.observations().back().theta);
  // The generator moved on (the failed batch drew its candidates), so
  // compare with a twin that drew the same and then succeeded.
  twin.SuggestBatch(6);
  EXPECT_EQ(bo.SuggestBatch(4), twin.SuggestBatch(4));
}

TEST(BayesianOptimizerTest, SuggestionsDoNotDependOnTheThreadCount) {
  // Sessions must replay from their seed on any machine: 1, 2 or 3 threads
  // give the same θ to the last bit, single suggestions and batches alike.
  std::vector<std::vector<Eigen::VectorXd>> runs;
  for (int threads : {1, 2, 3}) {
    BayesianOptimizer::Options options;
    options.seed = 11;
    options.num_threads = threads;
    BayesianOptimizer bo(kBraninLower, kBraninUpper, options);
    std::vector<Eigen::VectorXd> suggested;
    for (int i = 0; i < 9; ++i) {
      const Eigen::VectorXd theta = bo.Suggest();
      suggested.push_back(theta);
      bo.Register(theta, -Branin(theta));
    }
    for (const Eigen::VectorXd& theta : bo.SuggestBatch(3)) suggested.push_back(theta);
    EXPECT_EQ(bo.summary().fallback_suggestions, 0);
    runs.push_back(suggested);
  }
  for (size_t r = 1; r < runs.size(); ++r) {
    for (size_t i = 0; i < runs[0].size(); ++i) {
      ASSERT_EQ(runs[r][i], runs[0][i]) << "suggestion " << i << " with " << r + 1 << " threads";
    }
  }
}

TEST(BayesianOptimizerTest, BestIsTheHighestRegisteredValue) {
  BayesianOptimizer bo(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1));
  bo.Register(Eigen::Vector2d(0.1, 0.2), 1.0);
  bo.Register(Eigen::Vector2d(0.5, 0.5), 3.0);
  bo.Register(Eigen::Vector2d(0.9, 0.0), -2.0);
  const BayesianOptimizer::Observation best = bo.Best();
  EXPECT_EQ(best.value, 3.0);
  EXPECT_EQ(best.theta, Eigen::Vector2d(0.5, 0.5));
}

TEST(BayesianOptimizerTest, GuidesTowardsTheMaximumOfA1dFunction) {
  // f peaks at θ = 2 in [0, 5]; after a few guided steps BO samples near it.
  auto f = [](double t) { return -(t - 2.0) * (t - 2.0); };
  BayesianOptimizer bo(Eigen::VectorXd::Constant(1, 0.0),
                       Eigen::VectorXd::Constant(1, 5.0));
  for (int i = 0; i < 15; ++i) {
    const Eigen::VectorXd theta = bo.Suggest();
    bo.Register(theta, f(theta[0]));
  }
  EXPECT_NEAR(bo.Best().theta[0], 2.0, 0.05);
}

TEST(BayesianOptimizerTest, FailedGpFitFallsBackToARandomPointAndCountsIt) {
  BayesianOptimizer::Options options;
  options.init_points = 2;
  // Without jitter, two distinct θ closer than any length scale can resolve
  // give K = [[1, 1], [1, 1]] exactly: singular at every optimiser start.
  options.gp.alpha = 0.0;
  BayesianOptimizer bo(Eigen::VectorXd::Constant(1, 0.0),
                       Eigen::VectorXd::Constant(1, 1.0), options);
  bo.Register(Eigen::VectorXd::Constant(1, 0.0), 1.0);
  bo.Register(Eigen::VectorXd::Constant(1, 1e-300), 2.0);
  const Eigen::VectorXd theta = bo.Suggest();
  EXPECT_EQ(bo.summary().fallback_suggestions, 1);
  EXPECT_EQ(bo.summary().guided_suggestions, 0);
  EXPECT_FALSE(bo.summary().last_fallback_reason.empty());
  EXPECT_GE(theta[0], 0.0);
  EXPECT_LE(theta[0], 1.0);
}

TEST(BayesianOptimizerTest, BadInputThrowsInvalidArgument) {
  const Eigen::Vector2d lower(0, 0), upper(1, 1);
  EXPECT_THROW(BayesianOptimizer(Eigen::Vector2d(0, 0), Eigen::Vector3d(1, 1, 1)),
               InvalidArgument);
  EXPECT_THROW(BayesianOptimizer(Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 1)),
               InvalidArgument);
  EXPECT_THROW(BayesianOptimizer(Eigen::VectorXd(0), Eigen::VectorXd(0)),
               InvalidArgument);
  EXPECT_THROW(BayesianOptimizer(Eigen::Vector2d(0, -INFINITY), upper),
               InvalidArgument);
  EXPECT_THROW(BayesianOptimizer(Eigen::Vector2d(0, -1e308), Eigen::Vector2d(1, 1e308)),
               InvalidArgument);  // the width overflows
  BayesianOptimizer::Options bad_kappa;
  bad_kappa.kappa = -1.0;
  EXPECT_THROW(BayesianOptimizer(lower, upper, bad_kappa), InvalidArgument);
  BayesianOptimizer::Options bad_starts;
  bad_starts.n_random_candidates = 5;
  bad_starts.n_lbfgs_starts = 10;
  EXPECT_THROW(BayesianOptimizer(lower, upper, bad_starts), InvalidArgument);
  BayesianOptimizer::Options bad_gp;
  bad_gp.gp.nu = 0.5;
  EXPECT_THROW(BayesianOptimizer(lower, upper, bad_gp), InvalidArgument);

  BayesianOptimizer bo(lower, upper);
  EXPECT_THROW(bo.Best(), InvalidArgument);
  EXPECT_THROW(bo.Register(Eigen::Vector3d(0.5, 0.5, 0.5), 1.0), InvalidArgument);
  EXPECT_THROW(bo.Register(Eigen::Vector2d(0.5, 1.5), 1.0), InvalidArgument);
  EXPECT_THROW(bo.Register(Eigen::Vector2d(-0.1, 0.5), 1.0), InvalidArgument);
  EXPECT_THROW(bo.Register(Eigen::Vector2d(NAN, 0.5), 1.0), InvalidArgument);
  EXPECT_THROW(bo.Register(Eigen::Vector2d(0.5, 0.5), NAN), InvalidArgument);
  EXPECT_THROW(bo.Register(Eigen::Vector2d(0.5, 0.5), INFINITY), InvalidArgument);
  bo.Register(Eigen::Vector2d(0.5, 0.5), 1.0);
  EXPECT_THROW(bo.Register(Eigen::Vector2d(0.5, 0.5), 2.0), InvalidArgument);
  EXPECT_EQ(bo.num_observations(), 1);
  // Points on the bounds are inside.
  EXPECT_NO_THROW(bo.Register(upper, 0.0));
  EXPECT_NO_THROW(bo.Register(lower, 0.0));
}

}  // namespace
}  // namespace cred
