#include "common/likelihood.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "common/check.h"

namespace cred {
namespace {

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

std::vector<Preference> RandomPreferences(int count, int dim, uint64_t seed) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> normal;
  std::vector<Preference> preferences;
  for (int k = 0; k < count; ++k) {
    Preference p;
    p.phi_a = Eigen::VectorXd::NullaryExpr(dim, [&] { return normal(engine); });
    p.phi_b = Eigen::VectorXd::NullaryExpr(dim, [&] { return normal(engine); });
    p.answer = k % 3 == 0 ? Answer::kB : Answer::kA;
    preferences.push_back(p);
  }
  return preferences;
}

TEST(AnswerTest, EncodingIsThePapersSign) {
  EXPECT_EQ(AnswerSign(Answer::kA), 1);
  EXPECT_EQ(AnswerSign(Answer::kB), -1);
  EXPECT_EQ(AnswerFromCode(1), Answer::kA);
  EXPECT_EQ(AnswerFromCode(-1), Answer::kB);
  EXPECT_THROW(AnswerFromCode(0), InvalidArgument);
  EXPECT_THROW(AnswerFromCode(2), InvalidArgument);
}

TEST(AnswerTest, ParsesAndFormats) {
  EXPECT_EQ(ParseAnswer("A"), Answer::kA);
  EXPECT_EQ(ParseAnswer("b"), Answer::kB);
  EXPECT_EQ(ParseAnswer("  B\n"), Answer::kB);
  EXPECT_EQ(FormatAnswer(Answer::kA), "A");
  EXPECT_EQ(FormatAnswer(Answer::kB), "B");
  EXPECT_EQ(ParseAnswer(FormatAnswer(Answer::kB)), Answer::kB);
  for (const char* bad : {"", "C", "AB", "1", " "}) {
    EXPECT_THROW(ParseAnswer(bad), InvalidArgument) << '"' << bad << '"';
  }
  try {
    ParseAnswer("maybe");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("maybe"), std::string::npos) << e.what();
  }
}

TEST(LogSigmoidTest, StableAndAccurate) {
  for (double x : {-30.0, -3.0, -0.5, 0.0, 0.5, 3.0, 30.0}) {
    EXPECT_NEAR(LogSigmoid(x), std::log(1.0 / (1.0 + std::exp(-x))), 1e-12) << x;
    EXPECT_NEAR(Sigmoid(x), 1.0 / (1.0 + std::exp(-x)), 1e-15) << x;
  }
  // Where the naive forms overflow or round to log(0).
  EXPECT_NEAR(LogSigmoid(-1000.0), -1000.0, 1e-9);
  EXPECT_EQ(LogSigmoid(1000.0), 0.0);
  EXPECT_NEAR(LogSigmoid(40.0), -std::exp(-40.0), 1e-25);
  EXPECT_EQ(Sigmoid(-1000.0), 0.0);
  EXPECT_EQ(Sigmoid(1000.0), 1.0);
}

TEST(PreferenceProbabilityTest, BoltzmannWithBeta) {
  const Eigen::VectorXd w = Vec({1.0, 0.0});
  const Eigen::VectorXd a = Vec({2.0, 5.0});
  const Eigen::VectorXd b = Vec({1.0, -3.0});
  EXPECT_NEAR(PreferenceProbability(w, a, b), 1.0 / (1.0 + std::exp(-1.0)), 1e-15);
  EXPECT_NEAR(PreferenceProbability(w, a, b, 2.0), 1.0 / (1.0 + std::exp(-2.0)), 1e-15);
  EXPECT_NEAR(PreferenceProbability(w, a, b) + PreferenceProbability(w, b, a), 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(PreferenceProbability(w, a, a), 0.5);
}

TEST(PreferenceLikelihoodTest, SumsLogProbabilitiesOfTheAnswers) {
  const auto preferences = RandomPreferences(12, 3, 1);
  const Eigen::VectorXd w = Vec({0.3, -0.5, 0.2});
  const double beta = 1.7;
  double expected = 0.0;
  for (const Preference& p : preferences) {
    const double p_a = PreferenceProbability(w, p.phi_a, p.phi_b, beta);
    expected += std::log(p.answer == Answer::kA ? p_a : 1.0 - p_a);
  }
  const PreferenceLikelihood likelihood(3, preferences, beta);
  EXPECT_NEAR(likelihood.LogLikelihood(w), expected, 1e-12);
  EXPECT_NEAR(LogLikelihood(w, preferences, beta), expected, 1e-12);
  EXPECT_EQ(likelihood.num_answers(), 12);
  // Row k of the answer matrix is Iₖ(Φ_A − Φ_B).
  EXPECT_TRUE(likelihood.answer_matrix().row(0).isApprox(
      -(preferences[0].phi_a - preferences[0].phi_b).transpose()));
  EXPECT_TRUE(likelihood.answer_matrix().row(1).isApprox(
      (preferences[1].phi_a - preferences[1].phi_b).transpose()));
}

TEST(PreferenceLikelihoodTest, ManyWeightsAtOnceMatchOneByOne) {
  const auto preferences = RandomPreferences(30, 5, 2);
  const PreferenceLikelihood likelihood(5, preferences, 0.8);
  std::mt19937_64 engine(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const Eigen::MatrixXd weights = Eigen::MatrixXd::NullaryExpr(50, 5, [&] { return uniform(engine); });
  const Eigen::VectorXd batch = likelihood.BatchLogLikelihood(weights);
  ASSERT_EQ(batch.size(), 50);
  for (int s = 0; s < 50; ++s) {
    EXPECT_NEAR(batch[s], likelihood.LogLikelihood(Eigen::VectorXd(weights.row(s).transpose())),
                1e-10);
  }
  EXPECT_TRUE(BatchLogLikelihood(weights, preferences, 0.8).isApprox(batch));
}

TEST(PreferenceLikelihoodTest, NoAnswersIsFlat) {
  const PreferenceLikelihood likelihood(4, {});
  EXPECT_EQ(likelihood.LogLikelihood(Eigen::VectorXd::Constant(4, 0.3)), 0.0);
  EXPECT_TRUE(likelihood.BatchLogLikelihood(Eigen::MatrixXd::Ones(7, 4)).isZero());
}

TEST(PreferenceLikelihoodTest, AgreeingWeightsAreMoreLikely) {
  // Answers consistent with w: w scores higher than −w, more so with larger β.
  const Eigen::VectorXd w = Vec({0.6, -0.8});
  auto preferences = RandomPreferences(20, 2, 4);
  for (Preference& p : preferences) {
    p.answer = w.dot(p.phi_a - p.phi_b) >= 0 ? Answer::kA : Answer::kB;
  }
  const PreferenceLikelihood soft(2, preferences, 1.0);
  const PreferenceLikelihood sharp(2, preferences, 10.0);
  EXPECT_GT(soft.LogLikelihood(w), soft.LogLikelihood(-w));
  EXPECT_GT(sharp.LogLikelihood(w) - sharp.LogLikelihood(-w),
            soft.LogLikelihood(w) - soft.LogLikelihood(-w));
}

TEST(PreferenceLikelihoodTest, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto preferences = RandomPreferences(3, 3, 5);
  EXPECT_THROW(PreferenceLikelihood(0, preferences), InvalidArgument);
  EXPECT_THROW(PreferenceLikelihood(2, preferences), InvalidArgument);
  EXPECT_THROW(PreferenceLikelihood(3, preferences, 0.0), InvalidArgument);
  EXPECT_THROW(PreferenceLikelihood(3, preferences, nan), InvalidArgument);
  const PreferenceLikelihood likelihood(3, preferences);
  EXPECT_THROW(likelihood.LogLikelihood(Eigen::VectorXd::Zero(2)), InvalidArgument);
  EXPECT_THROW(likelihood.LogLikelihood(Vec({0.0, nan, 0.0})), InvalidArgument);
  EXPECT_THROW(likelihood.BatchLogLikelihood(Eigen::MatrixXd::Zero(4, 2)), InvalidArgument);
  preferences[1].phi_b[2] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(PreferenceLikelihood(3, preferences), InvalidArgument);
  preferences[1].phi_b[2] = 0.0;
  preferences[2].answer = static_cast<Answer>(0);
  EXPECT_THROW(PreferenceLikelihood(3, preferences), InvalidArgument);
  EXPECT_THROW(PreferenceProbability(Vec({1.0}), Vec({1.0, 2.0}), Vec({0.0})), InvalidArgument);
}

}  // namespace
}  // namespace cred
