// Every method of the paper builds a valid query on the real navigation
// domain, through the in-process planning backend.

#include "common/query_generator.h"

#include <gtest/gtest.h>

#include "common/belief.h"
#include "common/check.h"
#include "common/users.h"
#include "domains/registry.h"

namespace cred {
namespace {

class QueryGeneratorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    domain_ = MakeDomain({{"name", "navigation"}}).release();
    backend_ = new LocalPlanningBackend(*domain_);
  }
  static void TearDownTestSuite() {
    delete backend_;
    delete domain_;
  }
  // The belief after a few answers of the user-study user on random pairs.
  static Belief SomeBelief() {
    const int d = domain_->feature_dim();
    BeliefSampler::Options options;
    options.num_samples = 500;
    SimulatedUser::Options user;
    user.w = domain_->user_study_weights();
    SimulatedUser simulated(user);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> normal;
    std::vector<Preference> answers;
    for (int i = 0; i < 3; ++i) {
      Preference p;
      p.phi_a = Eigen::VectorXd::NullaryExpr(d, [&] { return normal(rng); });
      p.phi_b = Eigen::VectorXd::NullaryExpr(d, [&] { return normal(rng); });
      p.answer = simulated.Choose(i + 1, p.phi_a, p.phi_b);
      answers.push_back(p);
    }
    return BeliefSampler(options).Sample(d, answers);
  }
  static QueryGenerator::Options Small(Method method) {
    QueryGenerator::Options o;
    o.method = method;
    o.environment_evaluations = 8;
    o.seed = 11;
    return o;
  }
  static Domain* domain_;
  static LocalPlanningBackend* backend_;
};
Domain* QueryGeneratorTest::domain_ = nullptr;
LocalPlanningBackend* QueryGeneratorTest::backend_ = nullptr;

TEST_F(QueryGeneratorTest, EveryMethodProducesAValidQuery) {
  const Belief belief = SomeBelief();
  for (Method method : AllMethods()) {
    SCOPED_TRACE(MethodName(method));
    QueryGenerator generator(*domain_, *backend_, Small(method));
    const Query q = generator.Generate(belief, 1);
    EXPECT_EQ(q.method, method);
    EXPECT_TRUE(domain_->parameter_space().Contains(q.theta));
    EXPECT_EQ(q.a.features.size(), domain_->feature_dim());
    EXPECT_EQ(q.b.features.size(), domain_->feature_dim());
    EXPECT_GE(q.info_gain, 0.0);
    EXPECT_LE(q.info_gain, 1.0 + 1e-12);
    if (TrajectoryStrategyOf(method) != TrajectoryStrategy::kRandomRollouts) {
      EXPECT_TRUE(q.a.reached_goal && q.b.reached_goal);
    }
    const bool fixed = EnvironmentStrategyOf(method) == EnvironmentStrategy::kFixed;
    EXPECT_EQ(q.environments_evaluated, fixed ? 1 : 8);
    if (fixed) {
      EXPECT_EQ(q.theta, domain_->default_theta());
    }
    // Same planner budget per round, except CR's deterministic plans.
    EXPECT_EQ(q.trajectories_generated, method == Method::kCr ? 10 : 80);
  }
}

TEST_F(QueryGeneratorTest, CounterfactualQueriesAreInformative) {
  const Belief belief = SomeBelief();
  QueryGenerator cred(*domain_, *backend_, Small(Method::kCred));
  const Query q = cred.Generate(belief, 1);
  EXPECT_GT(q.info_gain, 0.05);
  EXPECT_NE(q.a.features, q.b.features);
}

TEST_F(QueryGeneratorTest, SameSeedAndRoundGiveTheSameQuery) {
  const Belief belief = SomeBelief();
  for (Method method : {Method::kCred, Method::kRrDr, Method::kMbp}) {
    SCOPED_TRACE(MethodName(method));
    QueryGenerator g1(*domain_, *backend_, Small(method));
    QueryGenerator g2(*domain_, *backend_, Small(method));
    const Query q1 = g1.Generate(belief, 2);
    const Query q2 = g2.Generate(belief, 2);
    EXPECT_EQ(q1.theta, q2.theta);
    EXPECT_EQ(q1.a.features, q2.a.features);
    EXPECT_EQ(q1.b.features, q2.b.features);
    EXPECT_EQ(q1.info_gain, q2.info_gain);
  }
}

// Plans through the real backend and counts the batches it was handed.
class CountingBackend : public PlanningBackend {
 public:
  explicit CountingBackend(PlanningBackend& inner) : inner_(inner) {}
  std::vector<std::vector<Trajectory>> Run(const std::vector<PlanJob>& jobs) override {
    ++calls;
    largest = std::max(largest, static_cast<int>(jobs.size()));
    return inner_.Run(jobs);
  }
  int calls = 0;
  int largest = 0;

 private:
  PlanningBackend& inner_;
};

// Warming up (the designer does before its first round) plans nothing and
// changes no query, for sequential and batch BO and for a method without BO.
TEST_F(QueryGeneratorTest, AWarmUpPlansNothingAndChangesNoQuery) {
  const Belief belief = SomeBelief();
  for (const auto& [method, q] :
       {std::pair{Method::kCred, 1}, std::pair{Method::kCred, 3}, std::pair{Method::kRrDr, 1}}) {
    SCOPED_TRACE(MethodName(method) + " q = " + std::to_string(q));
    QueryGenerator::Options options = Small(method);
    options.bo_batch = q;
    CountingBackend counting(*backend_);
    QueryGenerator warmed(*domain_, counting, options);
    warmed.WarmUp();
    EXPECT_EQ(counting.calls, 0);
    const Query a = warmed.Generate(belief, 2);
    const Query b = QueryGenerator(*domain_, *backend_, options).Generate(belief, 2);
    EXPECT_EQ(a.theta, b.theta);
    EXPECT_EQ(a.a.features, b.a.features);
    EXPECT_EQ(a.b.features, b.b.features);
    EXPECT_EQ(a.info_gain, b.info_gain);
  }
}

// Batch BO evaluates the same budget in fewer, larger batches, reproducibly;
// q = 1 is the sequential BO, one environment per batch after the initial 5.
TEST_F(QueryGeneratorTest, BatchBayesianOptimisationPlansQEnvironmentsAtOnce) {
  const Belief belief = SomeBelief();
  QueryGenerator::Options options = Small(Method::kCred);
  options.environment_evaluations = 13;  // 5 initial + 8 guided
  options.widening_steps = 0;
  CountingBackend sequential_backend(*backend_);
  const Query sequential = QueryGenerator(*domain_, sequential_backend, options).Generate(belief, 2);
  EXPECT_EQ(sequential_backend.calls, 1 + 8);
  options.bo_batch = 4;
  CountingBackend batch_backend(*backend_), again_backend(*backend_);
  const Query batch = QueryGenerator(*domain_, batch_backend, options).Generate(belief, 2);
  const Query again = QueryGenerator(*domain_, again_backend, options).Generate(belief, 2);
  EXPECT_EQ(batch_backend.calls, 1 + 2);
  EXPECT_EQ(batch_backend.largest, 5);
  EXPECT_EQ(batch.environments_evaluated, 13);
  EXPECT_EQ(sequential.environments_evaluated, 13);
  EXPECT_EQ(batch.theta, again.theta);
  EXPECT_EQ(batch.a.features, again.a.features);
  EXPECT_EQ(batch.b.features, again.b.features);
  EXPECT_GT(batch.info_gain, 0.0);
  // 6 initial points (BoInitPointsForWorkers at 16 workers) plan as one batch
  // of 6, then 4 and 3: the same budget.
  options.bayesian_optimization.init_points = 6;
  CountingBackend init6_backend(*backend_);
  const Query init6 = QueryGenerator(*domain_, init6_backend, options).Generate(belief, 2);
  EXPECT_EQ(init6_backend.calls, 1 + 2);
  EXPECT_EQ(init6_backend.largest, 6);
  EXPECT_EQ(init6.environments_evaluated, 13);
  options.bayesian_optimization.init_points = 5;
  options.bo_batch = 14;  // more than the budget
  EXPECT_THROW(QueryGenerator(*domain_, *backend_, options), InvalidArgument);
}

// A belief concentrated near the user-study weights: the M counterfactual
// plans coincide, as they do late in a session.
Belief ConcentratedBelief(const Eigen::VectorXd& w, double spread, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Belief belief;
  belief.samples.resize(500, w.size());
  for (int i = 0; i < 500; ++i) {
    for (int j = 0; j < w.size(); ++j) belief.samples(i, j) = w[j] + spread * normal(rng);
  }
  belief.mean = belief.samples.colwise().mean().transpose();
  return belief;
}

bool SameFeatures(const Trajectory& a, const Trajectory& b) {
  return (a.features - b.features).cwiseAbs().maxCoeff() <= 1e-9;
}

TEST_F(QueryGeneratorTest, NoMethodAsksTrajectoriesWithEqualFeatures) {
  const Eigen::VectorXd w = domain_->user_study_weights();
  for (double spread : {0.0, 0.01, 0.05}) {
    const Belief belief = ConcentratedBelief(w, spread, 5);
    for (Method method : AllMethods()) {
      SCOPED_TRACE(MethodName(method) + " spread " + std::to_string(spread));
      QueryGenerator generator(*domain_, *backend_, Small(method));
      for (int round = 1; round <= 3; ++round) {
        const Query q = generator.Generate(belief, round);
        EXPECT_FALSE(SameFeatures(q.a, q.b)) << "round " << round;
        EXPECT_GE(q.distinct_candidates, 2);
        if (TrajectoryStrategyOf(method) != TrajectoryStrategy::kCounterfactual) {
          EXPECT_EQ(q.widening_weights, 0);
        }
      }
    }
  }
}

TEST_F(QueryGeneratorTest, CollapsedCounterfactualPlansAreWidenedUntilInformative) {
  const Eigen::VectorXd w = domain_->user_study_weights();
  const Belief belief = ConcentratedBelief(w, 0.01, 6);
  for (Method method : {Method::kCred, Method::kCr}) {
    SCOPED_TRACE(MethodName(method));
    QueryGenerator::Options options = Small(method);
    QueryGenerator widened(*domain_, *backend_, options);
    const Query q = widened.Generate(belief, 1);
    options.widening_steps = 0;  // never widen: the M plans as they are
    QueryGenerator plain(*domain_, *backend_, options);
    Query p;
    try {
      p = plain.Generate(belief, 1);
    } catch (const std::runtime_error&) {
      p.info_gain = 0.0;  // every environment's M plans were one route
    }
    EXPECT_GT(q.widening_weights, 0);
    // CRED widens in the best of its environments; CR has only the default
    // one, whose few simple routes may all be nearly equal under this belief.
    if (method == Method::kCred) {
      EXPECT_GE(q.info_gain, 1e-3);
    }
    EXPECT_GT(q.info_gain, p.info_gain);
    EXPECT_EQ(p.widening_weights, 0);
    // Widening is part of the round's deterministic recipe.
    const Query again = QueryGenerator(*domain_, *backend_, Small(method)).Generate(belief, 1);
    EXPECT_EQ(again.a.features, q.a.features);
    EXPECT_EQ(again.b.features, q.b.features);
  }
}

TEST_F(QueryGeneratorTest, RejectsABeliefOfTheWrongDimension) {
  QueryGenerator generator(*domain_, *backend_, Small(Method::kCred));
  Belief wrong;
  wrong.samples = Eigen::MatrixXd::Zero(10, 3);
  wrong.mean = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(generator.Generate(wrong, 1), InvalidArgument);
  EXPECT_THROW(generator.Generate(SomeBelief(), 0), InvalidArgument);
}

TEST(QueryGeneratorOptionsTest, RejectsBadOptions) {
  const auto domain = MakeDomain({{"name", "navigation"}});
  LocalPlanningBackend backend(*domain);
  QueryGenerator::Options o;
  o.num_diverse_weights = 1;
  EXPECT_THROW(QueryGenerator(*domain, backend, o), InvalidArgument);
  o = {};
  o.environment_evaluations = 0;
  EXPECT_THROW(QueryGenerator(*domain, backend, o), InvalidArgument);
  o = {};
  o.epsilon = 1.5;
  EXPECT_THROW(QueryGenerator(*domain, backend, o), InvalidArgument);
  o = {};
  o.min_info_gain = std::nan("");
  EXPECT_THROW(QueryGenerator(*domain, backend, o), InvalidArgument);
  o = {};
  o.widening_steps = 5;
  EXPECT_THROW(QueryGenerator(*domain, backend, o), InvalidArgument);
}

TEST(BoBatchForWorkersTest, FillsTheWorkersWithEvenShares) {
  QueryGenerator::Options o;  // M = 10, 30 environments
  // At least 8 and at least W (up to 16), and q × M plans must share evenly:
  // 9 at W = 3 gives every worker 30, 16 at W = 16 every worker 10 and at
  // W = 32 every worker 5; 14 at W = 7; none at W = 64, so 16.
  const std::vector<std::pair<int, int>> expected = {
      {1, 8}, {2, 8}, {3, 9}, {4, 8}, {5, 8}, {6, 9}, {7, 14}, {8, 8}, {10, 10}, {12, 12},
      {16, 16}, {20, 16}, {24, 16}, {32, 16}, {64, 16}, {0, 8}};
  for (const auto& [workers, q] : expected) {
    EXPECT_EQ(BoBatchForWorkers(workers, o), q) << workers << " workers";
  }
  o.environment_evaluations = 3;  // never more than a round evaluates
  EXPECT_EQ(BoBatchForWorkers(16, o), 3);
  o.environment_evaluations = 12;  // no q in [8, 12] shares 10 plans each among 7
  EXPECT_EQ(BoBatchForWorkers(7, o), 12);
  o.environment_evaluations = 30;
  o.num_diverse_weights = 16;
  EXPECT_EQ(BoBatchForWorkers(4, o), 8);
  EXPECT_EQ(BoBatchForWorkers(16, o), 16);
  EXPECT_EQ(BoBatchForWorkers(32, o), 16);
  EXPECT_EQ(BoBatchForWorkers(3, o), 9);
  EXPECT_EQ(BoBatchForWorkers(12, o), 12);  // 192 plans, 16 each
}

// The initial random batch fills the plan steps that BO's 5 need anyway:
// 50 plans take 4 steps of 16 workers, which hold 64, so 6 environments (60).
TEST(BoInitPointsForWorkersTest, FillsThePlanStepsTheInitialPointsTake) {
  QueryGenerator::Options o;  // M = 10, 30 environments, init_points 5
  const std::vector<std::pair<int, int>> expected = {
      {0, 5}, {1, 5}, {2, 5}, {3, 5}, {4, 5}, {8, 5}, {11, 5}, {12, 6}, {13, 5},
      {15, 6}, {16, 6}, {24, 7}, {32, 6}, {40, 8}, {64, 6}};
  for (const auto& [workers, init] : expected) {
    EXPECT_EQ(BoInitPointsForWorkers(workers, o), init) << workers << " workers";
  }
  o.environment_evaluations = 5;  // never more than a round evaluates
  EXPECT_EQ(BoInitPointsForWorkers(16, o), 5);
  o.environment_evaluations = 30;
  o.bayesian_optimization.init_points = 8;  // 80 plans fill 5 steps of 16
  EXPECT_EQ(BoInitPointsForWorkers(16, o), 8);
  o.num_diverse_weights = 16;  // 128 plans take 4 steps of 32: no room
  EXPECT_EQ(BoInitPointsForWorkers(32, o), 8);
}

}  // namespace
}  // namespace cred
