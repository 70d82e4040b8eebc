#include "common/diversity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

#include "common/check.h"

namespace cred {
namespace {

Eigen::MatrixXd Rows(std::initializer_list<std::initializer_list<double>> rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& row : rows) {
    Eigen::Index j = 0;
    for (double x : row) m(i, j++) = x;
    ++i;
  }
  return m;
}

TEST(CosineDistanceTest, Values) {
  const Eigen::Vector2d x(1.0, 0.0), y(0.0, 2.0);
  EXPECT_NEAR(CosineDistance(x, x), 0.0, 1e-15);
  EXPECT_NEAR(CosineDistance(x, 3.0 * x), 0.0, 1e-15);
  EXPECT_NEAR(CosineDistance(x, -x), 2.0, 1e-15);
  EXPECT_NEAR(CosineDistance(x, y), 1.0, 1e-15);
  EXPECT_NEAR(CosineDistance(x, Eigen::Vector2d(1.0, 1.0)), 1.0 - std::sqrt(0.5), 1e-15);
  EXPECT_EQ(CosineDistance(x, Eigen::Vector2d::Zero()), 1.0);
  EXPECT_EQ(CosineDistance(Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()), 1.0);
  EXPECT_THROW(CosineDistance(x, Eigen::Vector3d::Ones()), InvalidArgument);
  EXPECT_THROW(CosineDistance(Eigen::VectorXd(), Eigen::VectorXd()), InvalidArgument);
}

TEST(SelectDiverseWeightsTest, HandExample) {
  const Eigen::MatrixXd samples = Rows({{0.9, 0.1}, {1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0},
                                        {0.99, 0.01}});
  // Nearest the mean direction (1, 0) is sample 1; then its opposite; then
  // the orthogonal one, at distance 1 from both.
  const std::vector<int> chosen = SelectDiverseWeights(samples, 3, Eigen::Vector2d(2.0, 0.0));
  EXPECT_EQ(chosen, (std::vector<int>{1, 2, 3}));
}

TEST(SelectDiverseWeightsTest, StartsNearestTheBeliefMean) {
  const Eigen::MatrixXd samples = Rows({{0.0, 1.0}, {1.0, 0.1}, {1.0, 1.0}, {-0.2, 0.5}});
  EXPECT_EQ(SelectDiverseWeights(samples, 1, Eigen::Vector2d(0.0, 1.0))[0], 0);
  EXPECT_EQ(SelectDiverseWeights(samples, 1, Eigen::Vector2d(1.0, 0.0))[0], 1);
  // Default anchor: the mean of the samples, (0.45, 0.65), nearest (1, 1).
  EXPECT_EQ(SelectDiverseWeights(samples, 1)[0], 2);
  // A zero mean has no direction: every distance is 1 and the first sample
  // is taken.
  EXPECT_EQ(SelectDiverseWeights(samples, 1, Eigen::Vector2d::Zero())[0], 0);
}

TEST(SelectDiverseWeightsTest, EachPickIsFarthestFromThoseBefore) {
  std::mt19937_64 engine(1);
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd samples = Eigen::MatrixXd::NullaryExpr(300, 5, [&] { return normal(engine); });
  const std::vector<int> chosen = SelectDiverseWeights(samples, 12);
  ASSERT_EQ(chosen.size(), 12u);
  std::vector<int> sorted = chosen;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "repeated index";
  auto min_distance_to = [&](int i, size_t prefix) {
    double d = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < prefix; ++k)
      d = std::min(d, CosineDistance(samples.row(i).transpose(), samples.row(chosen[k]).transpose()));
    return d;
  };
  for (size_t k = 1; k < chosen.size(); ++k) {
    const double picked = min_distance_to(chosen[k], k);
    for (int i = 0; i < samples.rows(); ++i) {
      if (std::find(chosen.begin(), chosen.begin() + k, i) != chosen.begin() + k) continue;
      EXPECT_LE(min_distance_to(i, k), picked + 1e-12) << "pick " << k << " candidate " << i;
    }
  }
}

TEST(SelectDiverseWeightsTest, DeterministicWithLowestIndexOnTies) {
  // Four copies of two directions: the first copy of each is taken first.
  const Eigen::MatrixXd samples =
      Rows({{1.0, 0.0}, {0.0, 1.0}, {1.0, 0.0}, {0.0, 1.0}, {2.0, 0.0}, {0.0, 3.0}});
  const std::vector<int> chosen = SelectDiverseWeights(samples, 4, Eigen::Vector2d(1.0, 0.0));
  EXPECT_EQ(chosen, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(SelectDiverseWeights(samples, 4, Eigen::Vector2d(1.0, 0.0)), chosen);
}

TEST(SelectDiverseWeightsTest, ZeroVectorsAreAtDistanceOne) {
  // The zero vector is at distance 1 from everything: farther than the near
  // duplicate of the first pick, nearer than its opposite.
  const Eigen::MatrixXd samples = Rows({{1.0, 0.0}, {0.99, 0.05}, {0.0, 0.0}, {-1.0, 0.0}});
  EXPECT_EQ(SelectDiverseWeights(samples, 3, Eigen::Vector2d(1.0, 0.0)),
            (std::vector<int>{0, 3, 2}));
}

TEST(SelectDiverseWeightsTest, AskingForAtLeastNReturnsAll) {
  const Eigen::MatrixXd samples = Rows({{1.0, 0.0}, {0.0, 1.0}, {-1.0, 0.5}});
  for (int count : {3, 10}) {
    std::vector<int> chosen = SelectDiverseWeights(samples, count);
    ASSERT_EQ(chosen.size(), 3u);
    std::sort(chosen.begin(), chosen.end());
    EXPECT_EQ(chosen, (std::vector<int>{0, 1, 2}));
  }
}

TEST(SelectDiverseWeightsTest, RejectsBadInput) {
  const Eigen::MatrixXd samples = Eigen::MatrixXd::Ones(4, 3);
  EXPECT_THROW(SelectDiverseWeights(samples, 0), InvalidArgument);
  EXPECT_THROW(SelectDiverseWeights(Eigen::MatrixXd(0, 3), 2), InvalidArgument);
  EXPECT_THROW(SelectDiverseWeights(samples, 2, Eigen::Vector2d::Ones()), InvalidArgument);
  Eigen::MatrixXd bad = samples;
  bad(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SelectDiverseWeights(bad, 2), InvalidArgument);
  EXPECT_THROW(SelectDiverseWeights(samples, 2, Eigen::Vector3d::Constant(
                                                   std::numeric_limits<double>::infinity())),
               InvalidArgument);
}

}  // namespace
}  // namespace cred
