#include "common/users.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "common/check.h"

namespace cred {
namespace {

TEST(GroundTruthUsersTest, TenDistinctUnitVectors) {
  for (int dim : {4, 5, 6}) {
    const auto users = GroundTruthUsers(dim, 7);
    ASSERT_EQ(users.size(), 10u);
    for (size_t i = 0; i < users.size(); ++i) {
      ASSERT_EQ(users[i].size(), dim);
      EXPECT_NEAR(users[i].norm(), 1.0, 1e-12);
      for (size_t j = i + 1; j < users.size(); ++j) {
        // Centres of 10 clusters of the sphere are far apart, not near-copies.
        EXPECT_LT(users[i].dot(users[j]), 0.8) << "d=" << dim << " users " << i << ", " << j;
      }
    }
  }
}

TEST(GroundTruthUsersTest, DeterministicPerSeed) {
  const auto a = GroundTruthUsers(5, 3);
  const auto b = GroundTruthUsers(5, 3);
  const auto c = GroundTruthUsers(5, 4);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
  double largest_change = 0.0;
  for (size_t i = 0; i < a.size(); ++i) largest_change = std::max(largest_change, (a[i] - c[i]).norm());
  EXPECT_GT(largest_change, 0.1);
}

TEST(GroundTruthUsersTest, ClustersOfTheCircleAreEvenlySpread) {
  // K-means of uniform points on a circle into 4 clusters: 4 arcs of ≈ 90°.
  const auto users = GroundTruthUsers(2, 1, 4, 4000);
  ASSERT_EQ(users.size(), 4u);
  std::vector<double> angles;
  for (const auto& u : users) angles.push_back(std::atan2(u[1], u[0]));
  std::sort(angles.begin(), angles.end());
  for (size_t i = 0; i < angles.size(); ++i) {
    double gap = (i + 1 < angles.size() ? angles[i + 1] : angles[0] + 2 * M_PI) - angles[i];
    EXPECT_NEAR(gap, M_PI / 2, 0.2) << "gap " << i;
  }
  // On the line the only two directions are the centres.
  auto line = GroundTruthUsers(1, 1, 2, 100);
  ASSERT_EQ(line.size(), 2u);
  EXPECT_EQ(std::abs(line[0][0]), 1.0);
  EXPECT_EQ(line[0][0], -line[1][0]);
}

TEST(GroundTruthUsersTest, RejectsBadInput) {
  EXPECT_THROW(GroundTruthUsers(0, 1), InvalidArgument);
  EXPECT_THROW(GroundTruthUsers(5, 1, 0), InvalidArgument);
  EXPECT_THROW(GroundTruthUsers(5, 1, 10, 5), InvalidArgument);
  EXPECT_THROW(GroundTruthUsers(1, 1, 3, 100), InvalidArgument);  // only ±1 exist
}

TEST(SimulatedUserTest, NoiselessUserAlwaysFollowsTheSign) {
  Eigen::VectorXd w(3);
  w << 3.0, -4.0, 0.0;
  SimulatedUser user({w});
  EXPECT_NEAR(user.w().norm(), 1.0, 1e-15);
  EXPECT_TRUE(user.w().isApprox(w / 5.0));
  std::mt19937_64 engine(2);
  std::normal_distribution<double> normal;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::VectorXd a = Eigen::VectorXd::NullaryExpr(3, [&] { return normal(engine); });
    const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(3, [&] { return normal(engine); });
    const Answer expected = w.dot(a - b) > 0 ? Answer::kA : Answer::kB;
    ASSERT_EQ(user.Choose(k, a, b), expected) << k;
  }
  // Equal rewards: A, as documented.
  const Eigen::Vector3d a(1.0, 1.0, 5.0), b(1.0, 1.0, -5.0);
  EXPECT_EQ(user.Choose(1, a, b), Answer::kA);
  EXPECT_EQ(user.Choose(1, b, a), Answer::kA);
}

TEST(SimulatedUserTest, BoltzmannUserAgreesAtTheExpectedRate) {
  SimulatedUser::Options options;
  options.w = Eigen::Vector2d(2.0, 0.0);  // normalised to (1, 0)
  options.rationality = SimulatedUser::Rationality::kBoltzmann;
  options.beta = 2.0;
  options.seed = 5;
  SimulatedUser user(options);
  const Eigen::Vector2d a(0.5, 0.0), b(0.0, 1.0);  // wᵀ(Φ_A − Φ_B) = 0.5
  const double expected = 1.0 / (1.0 + std::exp(-1.0));  // σ(β·0.5) ≈ 0.731
  const int n = 20000;
  int agree = 0;
  for (int k = 0; k < n; ++k) agree += user.Choose(k, a, b) == Answer::kA;
  // 4 standard deviations of a binomial proportion: ≈ 0.0125.
  EXPECT_NEAR(static_cast<double>(agree) / n, expected,
              4.0 * std::sqrt(expected * (1.0 - expected) / n));

  // Reproducible from the seed and the round (a second user with the same
  // seed, asked in another order, answers each round alike), and another
  // seed answers differently.
  SimulatedUser twin(options);
  options.seed = 6;
  SimulatedUser other(options);
  int same = 0, differ = 0;
  for (int k = 0; k < 200; ++k) {
    const Answer x = user.Choose(k, a, b);
    same += x == twin.Choose(k, a, b);
    differ += x != other.Choose(k, a, b);
  }
  EXPECT_EQ(same, 200);
  EXPECT_GT(differ, 0);
  int repeated = 0;
  for (int k = 199; k >= 0; --k) repeated += twin.Choose(k, a, b) == user.Choose(k, a, b);
  EXPECT_EQ(repeated, 200);
}

TEST(SimulatedUserTest, RejectsBadInput) {
  EXPECT_THROW(SimulatedUser({Eigen::VectorXd()}), InvalidArgument);
  EXPECT_THROW(SimulatedUser({Eigen::Vector2d::Zero()}), InvalidArgument);
  EXPECT_THROW(SimulatedUser({Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 1.0)}),
               InvalidArgument);
  SimulatedUser::Options options;
  options.w = Eigen::Vector2d(1.0, 0.0);
  options.beta = -1.0;
  EXPECT_THROW(SimulatedUser{options}, InvalidArgument);
  SimulatedUser user({Eigen::Vector2d(1.0, 0.0)});
  EXPECT_THROW(user.Choose(1, Eigen::Vector3d::Ones(), Eigen::Vector2d::Ones()), InvalidArgument);
  EXPECT_THROW(user.Choose(1, Eigen::Vector2d(std::numeric_limits<double>::infinity(), 0.0),
                           Eigen::Vector2d::Ones()),
               InvalidArgument);
}

TEST(UserStudyWeightsTest, ArePapersWeightsNormalised) {
  Eigen::VectorXd navigation(5), tabletop(4);
  navigation << -1.0, -0.1, -2.0, -5.0, -0.1;
  tabletop << -0.1, -0.1, -2.0, -1.0;
  EXPECT_NEAR(UserStudyNavigationWeights().norm(), 1.0, 1e-15);
  EXPECT_NEAR(UserStudyTabletopWeights().norm(), 1.0, 1e-15);
  EXPECT_TRUE(UserStudyNavigationWeights().isApprox(navigation / navigation.norm()));
  EXPECT_TRUE(UserStudyTabletopWeights().isApprox(tabletop / tabletop.norm()));
}

}  // namespace
}  // namespace cred
