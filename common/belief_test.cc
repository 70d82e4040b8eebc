#include "common/belief.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <random>

#include "common/check.h"

namespace cred {
namespace {

Eigen::VectorXd RandomUnitVector(int dim, std::mt19937_64& engine) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd w = Eigen::VectorXd::NullaryExpr(dim, [&] { return normal(engine); });
  return w.normalized();
}

// count noiseless answers of a user with weights w to queries whose features
// are standard normal.
std::vector<Preference> NoiselessAnswers(const Eigen::VectorXd& w, int count,
                                         std::mt19937_64& engine) {
  std::normal_distribution<double> normal;
  std::vector<Preference> preferences;
  for (int k = 0; k < count; ++k) {
    Preference p;
    p.phi_a = Eigen::VectorXd::NullaryExpr(w.size(), [&] { return normal(engine); });
    p.phi_b = Eigen::VectorXd::NullaryExpr(w.size(), [&] { return normal(engine); });
    p.answer = w.dot(p.phi_a - p.phi_b) >= 0.0 ? Answer::kA : Answer::kB;
    preferences.push_back(p);
  }
  return preferences;
}

BeliefSampler::Options WithSamples(int num_samples, uint64_t seed = 0) {
  BeliefSampler::Options options;
  options.num_samples = num_samples;
  options.seed = seed;
  return options;
}

// Without answers the belief is the prior, uniform in the unit ball: the mean
// is 0 and P(‖w‖ ≤ r) = rᵈ. Tolerances are about 4 standard errors at the
// chain's effective sample size (≈ 3500 in d = 2, ≈ 2000 in d = 5 for 4000
// samples): 0.04 on each mean coordinate (sd of a coordinate is 1/√(d+2)),
// 0.03 on the fraction in d = 2 (p = 0.25) and 0.015 in d = 5 (p = 0.031).
void ExpectUniformInBall(int dim, double fraction_tolerance) {
  const Belief belief = BeliefSampler(WithSamples(4000, 11)).Sample(dim, {});
  ASSERT_EQ(belief.num_samples(), 4000);
  ASSERT_EQ(belief.dim(), dim);
  EXPECT_EQ(belief.num_answers, 0);
  const Eigen::ArrayXd norms = belief.samples.rowwise().norm().array();
  EXPECT_LE(norms.maxCoeff(), 1.0);
  for (int j = 0; j < dim; ++j) EXPECT_NEAR(belief.mean[j], 0.0, 0.04) << "coordinate " << j;
  const double inner = (norms <= 0.5).cast<double>().mean();
  EXPECT_NEAR(inner, std::pow(0.5, dim), fraction_tolerance);
  // Half the volume lies beyond radius 0.5^(1/d).
  const double outer = (norms > std::pow(0.5, 1.0 / dim)).cast<double>().mean();
  EXPECT_NEAR(outer, 0.5, 0.06);
  EXPECT_GT(belief.effective_sample_size, 1000.0);
}

TEST(BeliefSamplerTest, NoAnswersGiveUniformSamplesInTheBall2D) { ExpectUniformInBall(2, 0.03); }
TEST(BeliefSamplerTest, NoAnswersGiveUniformSamplesInTheBall5D) { ExpectUniformInBall(5, 0.015); }

TEST(BeliefSamplerTest, MeanMatchesQuadratureOfThePosterior2D) {
  std::mt19937_64 engine(21);
  const Eigen::VectorXd w = RandomUnitVector(2, engine);
  const auto preferences = NoiselessAnswers(w, 15, engine);
  // The exact posterior mean on a fine grid of the disk.
  const PreferenceLikelihood likelihood(2, preferences);
  const int n = 801;
  Eigen::Vector2d weighted_sum = Eigen::Vector2d::Zero();
  double total = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::VectorXd x = Eigen::Vector2d(-1.0 + 2.0 * i / (n - 1), -1.0 + 2.0 * j / (n - 1));
      if (x.squaredNorm() > 1.0) continue;
      const double density = std::exp(likelihood.LogLikelihood(x));
      weighted_sum += density * x;
      total += density;
    }
  }
  const Eigen::Vector2d exact = weighted_sum / total;
  const Belief belief = BeliefSampler(WithSamples(4000, 3)).Sample(2, preferences);
  EXPECT_LT((belief.mean - exact).norm(), 0.03)
      << "sampled " << belief.mean.transpose() << ", exact " << exact.transpose();
}

TEST(BeliefSamplerTest, MeanMatchesImportanceSamplingOfThePosterior5D) {
  std::mt19937_64 engine(5);
  const Eigen::VectorXd w = RandomUnitVector(5, engine);
  const auto preferences = NoiselessAnswers(w, 30, engine);
  // Self-normalised importance sampling with the uniform prior as proposal:
  // independent of the chain, ~6000 effective draws.
  const PreferenceLikelihood likelihood(5, preferences);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  const int n = 200000;
  Eigen::MatrixXd draws(n, 5);
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd direction = RandomUnitVector(5, engine);
    draws.row(i) = std::pow(uniform(engine), 1.0 / 5.0) * direction.transpose();
  }
  const Eigen::VectorXd log_weights = likelihood.BatchLogLikelihood(draws);
  const Eigen::ArrayXd weights = (log_weights.array() - log_weights.maxCoeff()).exp();
  const Eigen::VectorXd exact =
      (draws.array().colwise() * weights).colwise().sum().transpose() / weights.sum();
  const Belief belief = BeliefSampler(WithSamples(4000, 8)).Sample(5, preferences);
  EXPECT_LT((belief.mean - exact).norm(), 0.05)
      << "sampled " << belief.mean.transpose() << ", importance sampling " << exact.transpose();
}

TEST(BeliefSamplerTest, NoiselessAnswersPointTheMeanAtTheTrueWeights) {
  // 40 noiseless answers to random queries, default options (β = 1, S = 1000).
  // The posterior itself is broad at β = 1, so single users scatter (cosine
  // 0.90–0.99 over seeds); the average over 10 users is what is stable.
  std::mt19937_64 engine(2024);
  double total_cosine = 0.0;
  for (int user = 0; user < 10; ++user) {
    const Eigen::VectorXd w = RandomUnitVector(5, engine);
    const auto preferences = NoiselessAnswers(w, 40, engine);
    const Belief belief = BeliefSampler(WithSamples(1000, user)).Sample(5, preferences);
    const double cosine = belief.mean.dot(w) / belief.mean.norm();
    EXPECT_GT(cosine, 0.85) << "user " << user;
    total_cosine += cosine;
    EXPECT_EQ(belief.num_answers, 40);
  }
  EXPECT_GT(total_cosine / 10.0, 0.95);
}

TEST(BeliefSamplerTest, SharperLikelihoodConcentratesTheBelief) {
  std::mt19937_64 engine(7);
  const Eigen::VectorXd w = RandomUnitVector(5, engine);
  const auto preferences = NoiselessAnswers(w, 40, engine);
  BeliefSampler::Options sharp = WithSamples(1000);
  sharp.beta = 20.0;
  const Belief soft_belief = BeliefSampler(WithSamples(1000)).Sample(5, preferences);
  const Belief sharp_belief = BeliefSampler(sharp).Sample(5, preferences);
  auto spread = [](const Belief& b) {
    return (b.samples.rowwise() - b.mean.transpose()).rowwise().squaredNorm().mean();
  };
  EXPECT_LT(spread(sharp_belief), 0.5 * spread(soft_belief));
  EXPECT_GT(sharp_belief.mean.dot(w) / sharp_belief.mean.norm(), 0.95);
}

TEST(BeliefSamplerTest, DeterministicPerSeed) {
  std::mt19937_64 engine(1);
  const auto preferences = NoiselessAnswers(RandomUnitVector(4, engine), 10, engine);
  const Belief a = BeliefSampler(WithSamples(500, 42)).Sample(4, preferences);
  const Belief b = BeliefSampler(WithSamples(500, 42)).Sample(4, preferences);
  const Belief c = BeliefSampler(WithSamples(500, 43)).Sample(4, preferences);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.acceptance_rate, b.acceptance_rate);
  EXPECT_EQ(a.effective_sample_size, b.effective_sample_size);
  EXPECT_FALSE(a.samples.isApprox(c.samples));
}

// The small-d path must give the chain Eigen gives, to the bit: its
// Cholesky factor and proposal step equal Eigen's on covariances like the
// sampler's (a scatter of states in the ball, scaled, plus ε·I) and on
// badly conditioned ones, and a matrix that is not positive definite fails
// in both, leaving the factor as it was.
TEST(BeliefSamplerTest, SmallDimensionArithmeticIsEigensToTheBit) {
  std::mt19937_64 engine(7);
  std::normal_distribution<double> normal;
  int compared = 0;
  for (int d = 1; d <= internal::kSmallDim; ++d) {
    SCOPED_TRACE("d = " + std::to_string(d));
    for (int trial = 0; trial < 2000; ++trial) {
      const int states = 2 + trial % 300;
      Eigen::MatrixXd points(states, d);
      for (int i = 0; i < states; ++i) {
        points.row(i) = 0.9 * RandomUnitVector(d, engine).transpose() *
                        std::pow(std::abs(normal(engine)), 0.3 + (trial % 7) * 0.5);
      }
      const Eigen::MatrixXd centred = points.rowwise() - points.colwise().mean();
      Eigen::MatrixXd covariance = (2.4 * 2.4 / d / (states - 1)) * (centred.transpose() * centred);
      covariance.diagonal().array() += 2.4 * 2.4 / d * 1e-6;
      const Eigen::LLT<Eigen::MatrixXd> llt(covariance);
      ASSERT_EQ(llt.info(), Eigen::Success);
      const Eigen::MatrixXd eigen_l = llt.matrixL();
      Eigen::MatrixXd l = Eigen::MatrixXd::Zero(d, d), work(d, d);
      ASSERT_TRUE(internal::SmallCholesky(d, covariance.data(), work.data(), l.data()));
      ASSERT_EQ(l, eigen_l) << "trial " << trial;
      const Eigen::VectorXd x =
          Eigen::VectorXd::NullaryExpr(d, [&] { return 0.3 * normal(engine); });
      const Eigen::VectorXd z = Eigen::VectorXd::NullaryExpr(d, [&] { return normal(engine); });
      Eigen::VectorXd eigen_y(d), y(d);
      eigen_y.noalias() = x + eigen_l.triangularView<Eigen::Lower>() * z;
      internal::SmallProposal(d, x.data(), l.data(), z.data(), y.data());
      ASSERT_EQ(y, eigen_y) << "trial " << trial;
      ++compared;
    }
    if (d >= 2) {
      Eigen::MatrixXd indefinite = Eigen::MatrixXd::Identity(d, d);
      indefinite(1, 0) = indefinite(0, 1) = 1.5;
      EXPECT_NE(Eigen::LLT<Eigen::MatrixXd>(indefinite).info(), Eigen::Success);
      Eigen::MatrixXd l = Eigen::MatrixXd::Constant(d, d, 4.0), work(d, d);
      EXPECT_FALSE(internal::SmallCholesky(d, indefinite.data(), work.data(), l.data()));
      EXPECT_EQ(l, Eigen::MatrixXd::Constant(d, d, 4.0));
    }
  }
  EXPECT_EQ(compared, 2000 * internal::kSmallDim);
}

TEST(BeliefSamplerTest, AcceptanceRateAndDiagnosticsAreSane) {
  std::mt19937_64 engine(3);
  for (int dim : {2, 5}) {
    const Eigen::VectorXd w = RandomUnitVector(dim, engine);
    for (int answers : {0, 30}) {
      const Belief belief =
          BeliefSampler().Sample(dim, NoiselessAnswers(w, answers, engine));
      EXPECT_GT(belief.acceptance_rate, 0.1) << "d=" << dim << " answers=" << answers;
      EXPECT_LT(belief.acceptance_rate, 0.7) << "d=" << dim << " answers=" << answers;
      EXPECT_GT(belief.effective_sample_size, 100.0);
      EXPECT_LE(belief.effective_sample_size, 1000.0 * 3.0);
      EXPECT_TRUE(belief.mean.isApprox(belief.samples.colwise().mean().transpose()));
    }
  }
}

TEST(BeliefSamplerTest, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const BeliefSampler sampler;
  EXPECT_THROW(sampler.Sample(0, {}), InvalidArgument);
  EXPECT_THROW(sampler.Sample(-3, {}), InvalidArgument);
  Preference p{Eigen::VectorXd::Ones(3), Eigen::VectorXd::Zero(3), Answer::kA};
  EXPECT_THROW(sampler.Sample(4, {p}), InvalidArgument);
  p.phi_a[1] = nan;
  EXPECT_THROW(sampler.Sample(3, {p}), InvalidArgument);

  auto bad = [](auto mutate) {
    BeliefSampler::Options options;
    mutate(options);
    return options;
  };
  EXPECT_THROW(BeliefSampler(bad([](auto& o) { o.num_samples = 0; })), InvalidArgument);
  EXPECT_THROW(BeliefSampler(bad([](auto& o) { o.thin = 0; })), InvalidArgument);
  EXPECT_THROW(BeliefSampler(bad([](auto& o) { o.burn_in = -1; })), InvalidArgument);
  EXPECT_THROW(BeliefSampler(bad([](auto& o) { o.beta = 0.0; })), InvalidArgument);
  EXPECT_THROW(BeliefSampler(bad([&](auto& o) { o.beta = nan; })), InvalidArgument);
  EXPECT_THROW(BeliefSampler(bad([](auto& o) { o.initial_proposal_scale = -1.0; })),
               InvalidArgument);
  EXPECT_THROW(BeliefSampler(bad([](auto& o) { o.epsilon = 0.0; })), InvalidArgument);
  EXPECT_THROW(BeliefSampler(bad([](auto& o) { o.adaptation_start = -1; })), InvalidArgument);
}

TEST(EffectiveSampleSizeTest, IndependentDrawsGiveAboutS) {
  std::mt19937_64 engine(9);
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd chain = Eigen::MatrixXd::NullaryExpr(20000, 3, [&] { return normal(engine); });
  EXPECT_NEAR(EffectiveSampleSize(chain), 20000.0, 2000.0);
}

TEST(EffectiveSampleSizeTest, AutoregressiveChainMatchesTheory) {
  // AR(1) with coefficient ρ: τ = (1 + ρ)/(1 − ρ), so ESS = S·(1 − ρ)/(1 + ρ).
  std::mt19937_64 engine(10);
  std::normal_distribution<double> normal;
  const double rho = 0.9;
  const int s = 50000;
  Eigen::MatrixXd chain(s, 2);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  for (int t = 0; t < s; ++t) {
    x = rho * x + std::sqrt(1.0 - rho * rho) * Eigen::Vector2d(normal(engine), normal(engine));
    chain.row(t) = x.transpose();
  }
  const double expected = s * (1.0 - rho) / (1.0 + rho);
  EXPECT_NEAR(EffectiveSampleSize(chain), expected, 0.2 * expected);
}

TEST(EffectiveSampleSizeTest, ConstantChainAndBadInput) {
  EXPECT_EQ(EffectiveSampleSize(Eigen::MatrixXd::Constant(100, 2, 0.3)), 1.0);
  EXPECT_THROW(EffectiveSampleSize(Eigen::MatrixXd(0, 2)), InvalidArgument);
  Eigen::MatrixXd chain = Eigen::MatrixXd::Zero(10, 2);
  chain(3, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(EffectiveSampleSize(chain), InvalidArgument);
}

}  // namespace
}  // namespace cred
