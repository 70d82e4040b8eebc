#include "common/information_gain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <random>

#include "common/check.h"

namespace cred {
namespace {

Eigen::MatrixXd RandomMatrix(int rows, int cols, double scale, uint64_t seed) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> normal(0.0, scale);
  return Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return normal(engine); });
}

// I(answer; w) = H(answer) − E_w H(answer | w) from the joint distribution of
// (sample, answer), with the naive logistic and entropies.
double BruteForceMutualInformation(const Eigen::VectorXd& ra, const Eigen::VectorXd& rb,
                                   double beta) {
  const int s = static_cast<int>(ra.size());
  double marginal[2] = {0.0, 0.0};
  double conditional_entropy = 0.0;
  for (int i = 0; i < s; ++i) {
    const double p_a = 1.0 / (1.0 + std::exp(-beta * (ra[i] - rb[i])));
    const double answer_given_w[2] = {p_a, 1.0 - p_a};
    for (double p : answer_given_w) {
      if (p > 0.0) conditional_entropy -= p * std::log2(p) / s;
    }
    marginal[0] += answer_given_w[0] / s;
    marginal[1] += answer_given_w[1] / s;
  }
  double answer_entropy = 0.0;
  for (double p : marginal) {
    if (p > 0.0) answer_entropy -= p * std::log2(p);
  }
  return answer_entropy - conditional_entropy;
}

// APReL's form: Σ over both answers of Σₛ p·log₂(S·p / Σₛ p) / S.
double AprelMutualInformation(const Eigen::VectorXd& ra, const Eigen::VectorXd& rb, double beta) {
  const double s = static_cast<double>(ra.size());
  double info = 0.0;
  for (double sign : {1.0, -1.0}) {
    const Eigen::ArrayXd p = 1.0 / (1.0 + (-sign * beta * (ra - rb).array()).exp());
    const double total = p.sum();
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      if (p[i] > 0.0) info += p[i] * std::log2(s * p[i] / total) / s;
    }
  }
  return info;
}

TEST(InformationGainTest, EqualsBruteForceAndAprelForms) {
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const Eigen::MatrixXd r = RandomMatrix(300, 2, 1.5, seed);
    const double beta = 0.5 + 0.25 * static_cast<double>(seed);
    const double mi = InformationGain(r.col(0), r.col(1), beta);
    EXPECT_NEAR(mi, BruteForceMutualInformation(r.col(0), r.col(1), beta), 1e-12) << seed;
    EXPECT_NEAR(mi, AprelMutualInformation(r.col(0), r.col(1), beta), 1e-12) << seed;
  }
}

TEST(InformationGainTest, ZeroWhenTheAnswerDoesNotDependOnW) {
  const Eigen::MatrixXd r = RandomMatrix(200, 1, 1.0, 1);
  EXPECT_EQ(InformationGain(r.col(0), r.col(0)), 0.0);
  // Every sample predicts the same answer probability: nothing to learn.
  const Eigen::VectorXd shifted = r.col(0).array() + 0.7;
  EXPECT_NEAR(InformationGain(r.col(0), shifted), 0.0, 1e-12);
}

TEST(InformationGainTest, SymmetricInAAndB) {
  const Eigen::MatrixXd r = RandomMatrix(500, 2, 2.0, 2);
  EXPECT_NEAR(InformationGain(r.col(0), r.col(1), 1.3), InformationGain(r.col(1), r.col(0), 1.3),
              1e-14);
}

TEST(InformationGainTest, BoundedByOneBitAndReachesItWhenSamplesSplitSharply) {
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const Eigen::MatrixXd r = RandomMatrix(100, 2, 0.1 + seed, seed);
    const double mi = InformationGain(r.col(0), r.col(1));
    EXPECT_GE(mi, 0.0);
    EXPECT_LE(mi, 1.0);
  }
  // Half the samples are sure of A, half of B: one full bit, no overflow.
  Eigen::VectorXd ra(4), rb = Eigen::VectorXd::Zero(4);
  ra << 800.0, -800.0, 900.0, -900.0;
  EXPECT_NEAR(InformationGain(ra, rb), 1.0, 1e-12);
  // All sure of A: the answer is known in advance.
  EXPECT_NEAR(InformationGain(ra.cwiseAbs(), rb), 0.0, 1e-12);
}

TEST(InformationGainTest, BetaScalesTheRewardDifference) {
  const Eigen::MatrixXd r = RandomMatrix(300, 2, 1.0, 3);
  EXPECT_NEAR(InformationGain(r.col(0), r.col(1), 2.5),
              InformationGain(2.5 * r.col(0), 2.5 * r.col(1), 1.0), 1e-13);
}

TEST(RewardMatrixTest, IsSamplesTimesFeaturesTransposed) {
  Eigen::MatrixXd samples(2, 3), features(2, 3);
  samples << 1, 0, -1,  //
      0.5, 0.5, 0;
  features << 2, 3, 4,  //
      -1, 0, 1;
  Eigen::MatrixXd expected(2, 2);
  expected << -2, -2,  //
      2.5, -0.5;
  EXPECT_TRUE(RewardMatrix(samples, features).isApprox(expected));
  EXPECT_THROW(RewardMatrix(samples, Eigen::MatrixXd::Zero(2, 2)), InvalidArgument);
  EXPECT_THROW(RewardMatrix(Eigen::MatrixXd(0, 3), features), InvalidArgument);
  features(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(RewardMatrix(samples, features), InvalidArgument);
}

TEST(PairwiseInformationGainTest, EqualsPairByPair) {
  const Eigen::MatrixXd samples = RandomMatrix(1000, 5, 0.4, 4);
  const Eigen::MatrixXd features = RandomMatrix(10, 5, 1.0, 5);
  const Eigen::MatrixXd rewards = RewardMatrix(samples, features);
  const Eigen::MatrixXd pairwise = PairwiseInformationGain(rewards, 1.5);
  ASSERT_EQ(pairwise.rows(), 10);
  ASSERT_EQ(pairwise.cols(), 10);
  for (int a = 0; a < 10; ++a) {
    EXPECT_EQ(pairwise(a, a), 0.0);
    for (int b = 0; b < 10; ++b) {
      if (a == b) continue;
      EXPECT_NEAR(pairwise(a, b), InformationGain(rewards.col(a), rewards.col(b), 1.5), 1e-14);
      EXPECT_EQ(pairwise(a, b), pairwise(b, a));
    }
  }
  EXPECT_EQ(PairwiseInformationGain(rewards.leftCols(1)).size(), 1);
}

TEST(PairwiseInformationGainTest, EqualsPairByPairForWidelySpreadRewards) {
  // Rewards tens apart (in neighbouring bands) and hundreds apart (many bands).
  for (double scale : {30.0, 400.0}) {
    const Eigen::MatrixXd rewards = RandomMatrix(700, 6, scale, 8);
    const Eigen::MatrixXd pairwise = PairwiseInformationGain(rewards, 1.0);
    for (int a = 0; a < 6; ++a) {
      for (int b = a + 1; b < 6; ++b) {
        const double expected = BruteForceMutualInformation(rewards.col(a), rewards.col(b), 1.0);
        EXPECT_NEAR(pairwise(a, b), expected, 1e-12) << "scale " << scale;
        EXPECT_GE(pairwise(a, b), 0.0);
        EXPECT_LE(pairwise(a, b), 1.0);
      }
    }
  }
}

// Spreads far beyond the factorised form's range (rewards thousands apart):
// the banded form must give the margin form's values (InformationGain, one
// exp and log per entry, exact in the tails) pair by pair.
TEST(PairwiseInformationGainTest, EqualsMarginFormForAnyRewardSpread) {
  for (double scale : {150.0, 2000.0, 1e5, 1e12}) {
    for (double beta : {0.5, 1.0, 3.0}) {
      Eigen::MatrixXd rewards = RandomMatrix(600, 12, scale, 11);
      // Near-ties inside the spread: the informative pairs sit in one band.
      rewards.col(3) = rewards.col(2) + RandomMatrix(600, 1, 0.7, 12);
      rewards.col(5) = rewards.col(4).array() + 90.0;  // one band apart or two
      const Eigen::MatrixXd pairwise = PairwiseInformationGain(rewards, beta);
      for (int a = 0; a < 12; ++a) {
        for (int b = a + 1; b < 12; ++b) {
          const double expected = InformationGain(rewards.col(a), rewards.col(b), beta);
          // Rewards of 1e5 carry ~1e−11 of rounding into every margin.
          EXPECT_NEAR(pairwise(a, b), expected, scale > 1e4 ? 1e-10 : 1e-12)
              << "scale " << scale << " beta " << beta << " pair " << a << "," << b;
        }
      }
      EXPECT_GT(pairwise(2, 3), 0.01) << "scale " << scale;
    }
  }
}

// One sample whose rewards spread widely switches the whole matrix to the
// banded form; samples with ordinary spreads must score as before.
TEST(PairwiseInformationGainTest, OneWideSampleDoesNotChangeTheOthers) {
  Eigen::MatrixXd rewards = RandomMatrix(500, 8, 1.0, 21);
  const Eigen::MatrixXd ordinary = PairwiseInformationGain(rewards.topRows(499));
  rewards.row(499) = RandomMatrix(1, 8, 5000.0, 22);
  const Eigen::MatrixXd mixed = PairwiseInformationGain(rewards);
  for (int a = 0; a < 8; ++a) {
    for (int b = a + 1; b < 8; ++b) {
      EXPECT_NEAR(mixed(a, b), InformationGain(rewards.col(a), rewards.col(b)), 1e-13);
      // The wide sample answers with certainty, so it moves the value a little.
      EXPECT_NEAR(mixed(a, b), ordinary(a, b), 0.01);
    }
  }
}

// The mutual information from each margin x = β(R_A − R_B) in long double:
// σ and the entropy from e^−|x|, with neither shared exps nor bands.
double LongDoubleMutualInformation(const Eigen::VectorXd& ra, const Eigen::VectorXd& rb,
                                   double beta) {
  long double sum_p = 0.0L, sum_h = 0.0L;
  for (Eigen::Index i = 0; i < ra.size(); ++i) {
    const long double x = static_cast<long double>(beta) *
                          (static_cast<long double>(ra[i]) - static_cast<long double>(rb[i]));
    const long double e = std::exp(-std::fabs(x));
    const long double q = e / (1.0L + e);  // σ(−|x|)
    sum_p += x >= 0.0L ? 1.0L - q : q;
    sum_h += std::log1p(e) + std::fabs(x) * q;
  }
  const long double s = static_cast<long double>(ra.size());
  const long double p = sum_p / s;
  long double h = 0.0L;
  if (p > 0.0L) h -= p * std::log(p);
  if (p < 1.0L) h -= (1.0L - p) * std::log1p(-p);
  return static_cast<double>((h - sum_h / s) / std::log(2.0L));
}

// Pairs at every distance the banded kernel tells apart: in one band, in
// neighbouring ones, near the distance where a pair counts as decided (3 to 4
// bands of 22.2), where drops are capped (29 bands, ≈ 640) and far beyond,
// with S not a multiple of the kernel's groups or blocks, against the long
// double reference.
TEST(PairwiseInformationGainTest, EqualsLongDoubleReferenceAtEveryDistance) {
  const int s = 301;
  const Eigen::VectorXd base = RandomMatrix(s, 1, 3000.0, 31).col(0);
  const double offsets[] = {0.0, 0.8, 15.0, 30.0, 55.0, 70.0, 90.0, 640.0, 700.0, -45.0, -66.0};
  const int m = static_cast<int>(std::size(offsets));
  Eigen::MatrixXd rewards(s, m);
  for (int k = 0; k < m; ++k) {
    // Each column's offset varies around its mean, so that pairs straddle
    // band edges and the decided distance in some samples and not in others.
    rewards.col(k) = base.array() + offsets[k] +
                     RandomMatrix(s, 1, 0.2 * std::abs(offsets[k]) + 1.0, 40 + k).col(0).array();
  }
  for (double beta : {0.3, 1.0, 2.0}) {
    const Eigen::MatrixXd pairwise = PairwiseInformationGain(rewards, beta);
    for (int a = 0; a < m; ++a) {
      for (int b = a + 1; b < m; ++b) {
        const double expected = LongDoubleMutualInformation(rewards.col(a), rewards.col(b), beta);
        EXPECT_NEAR(pairwise(a, b), expected, 1e-12)
            << "beta " << beta << " pair " << a << "," << b;
      }
    }
  }
}

// Pairs nearly decided in every sample, by margins of 25–80 or 45–155, where
// the answer probabilities are 1e−11 to 1e−35 from certain: their tiny
// information to within the rounding of ln t − y (1e−14), and exactly 0 for a
// pair whose margins are all beyond the decided distance (125–180).
TEST(PairwiseInformationGainTest, TailsOfNearlyDecidedPairs) {
  const int s = 200;
  Eigen::MatrixXd rewards(s, 3);
  std::mt19937_64 engine(50);
  std::uniform_real_distribution<double> margin(25.0, 80.0), level(-5000.0, 5000.0);
  for (int i = 0; i < s; ++i) {
    rewards(i, 0) = level(engine);
    rewards(i, 1) = rewards(i, 0) - margin(engine);
    rewards(i, 2) = rewards(i, 0) - 100.0 - margin(engine);
  }
  const Eigen::MatrixXd pairwise = PairwiseInformationGain(rewards);
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      EXPECT_NEAR(pairwise(a, b), LongDoubleMutualInformation(rewards.col(a), rewards.col(b), 1.0),
                  1e-14)
          << a << "," << b;
    }
  }
  EXPECT_EQ(pairwise(0, 2), 0.0);
}

TEST(MostInformativePairTest, PicksTheLargestWithLowestPairOnTies) {
  Eigen::MatrixXd pairwise = Eigen::MatrixXd::Zero(4, 4);
  auto set = [&](int a, int b, double v) { pairwise(a, b) = pairwise(b, a) = v; };
  set(0, 1, 0.2);
  set(1, 3, 0.6);
  set(2, 3, 0.6);
  set(0, 2, 0.5);
  BestPair best = MostInformativePair(pairwise);
  EXPECT_EQ(best.a, 1);
  EXPECT_EQ(best.b, 3);
  EXPECT_EQ(best.info_gain, 0.6);
  // All equal (e.g. all zero): the first pair.
  best = MostInformativePair(Eigen::MatrixXd::Zero(3, 3));
  EXPECT_EQ(best.a, 0);
  EXPECT_EQ(best.b, 1);
}

TEST(MostInformativePairTest, AgreesWithExhaustiveSearchOnRealRewards) {
  const Eigen::MatrixXd rewards =
      RewardMatrix(RandomMatrix(400, 4, 0.5, 6), RandomMatrix(8, 4, 1.0, 7));
  const BestPair best = MostInformativePair(PairwiseInformationGain(rewards));
  for (int a = 0; a < 8; ++a)
    for (int b = a + 1; b < 8; ++b)
      EXPECT_LE(InformationGain(rewards.col(a), rewards.col(b)), best.info_gain + 1e-15);
  EXPECT_NEAR(best.info_gain, InformationGain(rewards.col(best.a), rewards.col(best.b)), 1e-14);
}

TEST(InformationGainTest, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::VectorXd r3 = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(InformationGain(r3, Eigen::VectorXd::Ones(2)), InvalidArgument);
  EXPECT_THROW(InformationGain(Eigen::VectorXd(), Eigen::VectorXd()), InvalidArgument);
  EXPECT_THROW(InformationGain(r3, r3, 0.0), InvalidArgument);
  EXPECT_THROW(InformationGain(r3, r3, -1.0), InvalidArgument);
  Eigen::VectorXd bad = r3;
  bad[1] = nan;
  EXPECT_THROW(InformationGain(bad, r3), InvalidArgument);
  EXPECT_THROW(PairwiseInformationGain(Eigen::MatrixXd(0, 3)), InvalidArgument);
  EXPECT_THROW(PairwiseInformationGain(Eigen::MatrixXd::Constant(2, 2, nan)), InvalidArgument);
  EXPECT_THROW(PairwiseInformationGain(Eigen::MatrixXd::Ones(2, 2), nan), InvalidArgument);
  EXPECT_THROW(MostInformativePair(Eigen::MatrixXd::Zero(1, 1)), InvalidArgument);
  EXPECT_THROW(MostInformativePair(Eigen::MatrixXd::Zero(2, 3)), InvalidArgument);
  EXPECT_THROW(MostInformativePair(Eigen::MatrixXd::Constant(2, 2, nan)), InvalidArgument);
}

}  // namespace
}  // namespace cred
