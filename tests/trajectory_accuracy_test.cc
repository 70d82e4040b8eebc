// The second accuracy column: Pearson r over real trajectories of a domain.

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "common/accuracy.h"
#include "common/check.h"
#include "domains/navigation/navigation_domain.h"
#include "domains/registry.h"

namespace cred {
namespace {

class TrajectoryAccuracyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { domain_ = MakeDomain({{"name", "navigation"}}).release(); }
  static void TearDownTestSuite() { delete domain_; }
  static Domain* domain_;
};
Domain* TrajectoryAccuracyTest::domain_ = nullptr;

TEST_F(TrajectoryAccuracyTest, ScoresRealRoutesOfTheDomain) {
  TrajectoryAccuracy::Options options;
  options.environments = 3;
  options.plans = 5;
  options.rollouts = 2;
  const TrajectoryAccuracy accuracy(*domain_, options);
  ASSERT_EQ(accuracy.features().rows(), 3 * (5 + 2));
  ASSERT_EQ(accuracy.features().cols(), domain_->feature_dim());
  // Every plan is a route from start to goal: at least the shortest route long.
  const auto& navigation = dynamic_cast<const NavigationDomain&>(*domain_);
  const double shortest = navigation.length_scale_m() / navigation.length_unit_m();
  for (Eigen::Index i = 0; i < accuracy.features().rows(); ++i) {
    EXPECT_GT(accuracy.features()(i, 0), 0.0) << "trajectory " << i;
    if (i % 7 < 5) {
      EXPECT_GE(accuracy.features()(i, 0), shortest - 1e-9) << "plan " << i;
    }
  }
  // The same options give the same trajectories.
  EXPECT_EQ(TrajectoryAccuracy(*domain_, options).features(), accuracy.features());
}

TEST_F(TrajectoryAccuracyTest, PerfectOppositeScaleInvariantAndBoundedLikeTheGrid) {
  const TrajectoryAccuracy accuracy(*domain_);
  const Eigen::VectorXd w = domain_->user_study_weights();
  EXPECT_NEAR(accuracy.Evaluate(w, w), 1.0, 1e-12);
  EXPECT_NEAR(accuracy.Evaluate(w, -w), -1.0, 1e-12);
  EXPECT_NEAR(accuracy.Evaluate(w, 0.3 * w), 1.0, 1e-12);
  EXPECT_EQ(accuracy.Evaluate(w, Eigen::VectorXd::Zero(w.size())), 0.0);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal;
  const FeatureRanges ranges = domain_->feature_ranges();
  const RewardAccuracy grid(ranges.lower, ranges.upper);
  int disagreements = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::VectorXd est = Eigen::VectorXd::NullaryExpr(w.size(), [&] { return normal(rng); });
    const double r = accuracy.Evaluate(w, est);
    EXPECT_GE(r, -1.0 - 1e-12);
    EXPECT_LE(r, 1.0 + 1e-12);
    // The two columns measure different things: they can disagree in sign.
    if (r * grid.Evaluate(w, est) < 0.0) ++disagreements;
  }
  EXPECT_GT(disagreements, 0);
}

TEST_F(TrajectoryAccuracyTest, RejectsBadInput) {
  TrajectoryAccuracy::Options options;
  options.environments = 0;
  EXPECT_THROW(TrajectoryAccuracy(*domain_, options), InvalidArgument);
  options = {};
  options.plans = 0;
  options.rollouts = 0;
  EXPECT_THROW(TrajectoryAccuracy(*domain_, options), InvalidArgument);
  const TrajectoryAccuracy accuracy(*domain_);
  const Eigen::VectorXd w = domain_->user_study_weights();
  EXPECT_THROW(accuracy.Evaluate(w, Eigen::VectorXd::Ones(2)), InvalidArgument);
  Eigen::VectorXd nan = w;
  nan[0] = std::nan("");
  EXPECT_THROW(accuracy.Evaluate(w, nan), InvalidArgument);
}

}  // namespace
}  // namespace cred
