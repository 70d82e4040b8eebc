#include "common/accuracy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/check.h"

namespace cred {
namespace {

TEST(PearsonCorrelationTest, Values) {
  Eigen::VectorXd x(4), y(4);
  x << 1, 2, 3, 4;
  y << 2, 4, 6, 8;
  EXPECT_NEAR(PearsonCorrelation(x, y), 1.0, 1e-15);
  EXPECT_NEAR(PearsonCorrelation(x, -y), -1.0, 1e-15);
  y << 1, 3, 2, 4;  // deviations (−1.5, 0.5, −0.5, 1.5) vs (−1.5, −0.5, 0.5, 1.5): r = 4/5
  EXPECT_NEAR(PearsonCorrelation(x, y), 0.8, 1e-15);
  EXPECT_EQ(PearsonCorrelation(x, Eigen::VectorXd::Constant(4, 3.0)), 0.0);
  EXPECT_THROW(PearsonCorrelation(x, Eigen::VectorXd::Ones(3)), InvalidArgument);
  EXPECT_THROW(PearsonCorrelation(Eigen::VectorXd::Ones(1), Eigen::VectorXd::Ones(1)),
               InvalidArgument);
  y[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PearsonCorrelation(x, y), InvalidArgument);
}

TEST(RewardAccuracyTest, GridSpansTheRanges) {
  Eigen::VectorXd lower(3), upper(3);
  lower << -1, 0, 2;
  upper << 1, 10, 2;  // a feature of zero range is allowed
  const RewardAccuracy accuracy(lower, upper);
  EXPECT_EQ(accuracy.points_per_dim(), 5);
  ASSERT_EQ(accuracy.grid().rows(), 125);
  ASSERT_EQ(accuracy.grid().cols(), 3);
  EXPECT_TRUE(accuracy.grid().colwise().minCoeff().transpose().isApprox(lower));
  EXPECT_TRUE(accuracy.grid().colwise().maxCoeff().transpose().isApprox(upper));
  // First feature fastest: −1, −0.5, 0, 0.5, 1.
  EXPECT_DOUBLE_EQ(accuracy.grid()(1, 0), -0.5);
  EXPECT_DOUBLE_EQ(accuracy.grid()(5, 1), 2.5);
}

TEST(RewardAccuracyTest, AutomaticGridStaysBounded) {
  for (int d : {1, 5, 7, 8, 9, 10, 11, 16}) {
    const RewardAccuracy accuracy(Eigen::VectorXd::Zero(d), Eigen::VectorXd::Ones(d));
    EXPECT_LE(accuracy.grid().rows(), 100000) << "d = " << d;
    EXPECT_GE(accuracy.points_per_dim(), 2) << "d = " << d;
    if (d <= 7) {
      EXPECT_EQ(accuracy.points_per_dim(), 5);
    }
  }
  EXPECT_EQ(RewardAccuracy(Eigen::VectorXd::Zero(8), Eigen::VectorXd::Ones(8)).points_per_dim(),
            4);
  EXPECT_THROW(RewardAccuracy(Eigen::VectorXd::Zero(17), Eigen::VectorXd::Ones(17)),
               InvalidArgument);
  RewardAccuracy::Options options;
  options.points_per_dim = 11;
  EXPECT_EQ(RewardAccuracy(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2), options)
                .grid()
                .rows(),
            121);
  options.points_per_dim = 100;
  EXPECT_THROW(RewardAccuracy(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3), options),
               InvalidArgument);
}

TEST(RewardAccuracyTest, PerfectOppositeAndScaleInvariant) {
  Eigen::VectorXd lower(4), upper(4), w(4);
  lower << 0, -1, 0, 0;
  upper << 1, 1, 3, 0.5;
  w << 0.3, -0.5, 0.1, 0.8;
  const RewardAccuracy accuracy(lower, upper);
  EXPECT_NEAR(accuracy.Evaluate(w, w), 1.0, 1e-12);
  EXPECT_NEAR(accuracy.Evaluate(w, -w), -1.0, 1e-12);
  Eigen::VectorXd estimate(4);
  estimate << 0.2, -0.1, 0.4, 0.3;
  const double r = accuracy.Evaluate(w, estimate);
  EXPECT_GT(r, -1.0);
  EXPECT_LT(r, 1.0);
  EXPECT_NEAR(accuracy.Evaluate(w, 7.5 * estimate), r, 1e-12);
  EXPECT_NEAR(accuracy.Evaluate(0.01 * w, estimate), r, 1e-12);
  EXPECT_NEAR(accuracy.Evaluate(estimate, w), r, 1e-12);
}

TEST(RewardAccuracyTest, HandComputedCase) {
  // Grid {0,1}²: φ = (0,0), (1,0), (0,1), (1,1). R_true = φ₁ → 0,1,0,1;
  // R_est = φ₁ + φ₂ → 0,1,1,2. Deviations (∓½) and (−1,0,0,1):
  // cov = 1, var_true = 1, var_est = 2, so r = 1/√2.
  RewardAccuracy::Options options;
  options.points_per_dim = 2;
  const RewardAccuracy accuracy(Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones(), options);
  EXPECT_NEAR(accuracy.Evaluate(Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(1.0, 1.0)),
              1.0 / std::sqrt(2.0), 1e-15);
}

TEST(RewardAccuracyTest, ZeroEstimateScoresZero) {
  const RewardAccuracy accuracy(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3));
  EXPECT_EQ(accuracy.Evaluate(Eigen::Vector3d(1.0, 2.0, 3.0), Eigen::Vector3d::Zero()), 0.0);
}

TEST(RewardAccuracyTest, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(RewardAccuracy(Eigen::VectorXd(), Eigen::VectorXd()), InvalidArgument);
  EXPECT_THROW(RewardAccuracy(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(3)),
               InvalidArgument);
  EXPECT_THROW(RewardAccuracy(Eigen::Vector2d(0.0, 2.0), Eigen::Vector2d(1.0, 1.0)),
               InvalidArgument);
  EXPECT_THROW(RewardAccuracy(Eigen::Vector2d(0.0, nan), Eigen::Vector2d(1.0, 1.0)),
               InvalidArgument);
  RewardAccuracy::Options options;
  options.points_per_dim = 1;
  EXPECT_THROW(RewardAccuracy(Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones(), options),
               InvalidArgument);
  const RewardAccuracy accuracy(Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones());
  EXPECT_THROW(accuracy.Evaluate(Eigen::Vector3d::Ones(), Eigen::Vector2d::Ones()),
               InvalidArgument);
  EXPECT_THROW(accuracy.Evaluate(Eigen::Vector2d(nan, 1.0), Eigen::Vector2d::Ones()),
               InvalidArgument);
}

}  // namespace
}  // namespace cred
