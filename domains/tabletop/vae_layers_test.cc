#include "domains/tabletop/vae_layers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <utility>

#include "common/check.h"
#include "common/splitmix.h"

namespace cred {
namespace {

Eigen::MatrixXd Random(int rows, int cols, SplitMix64* rng, double scale = 1.0) {
  Eigen::MatrixXd m(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) m(r, c) = scale * (2.0 * rng->Uniform() - 1.0);
  return m;
}

// Central difference of f at x along every coordinate.
Eigen::MatrixXd NumericGradient(const std::function<double(const Eigen::MatrixXd&)>& f,
                                Eigen::MatrixXd x, double h = 1e-6) {
  Eigen::MatrixXd g(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double saved = x(i);
    x(i) = saved + h;
    const double up = f(x);
    x(i) = saved - h;
    const double down = f(x);
    x(i) = saved;
    g(i) = (up - down) / (2.0 * h);
  }
  return g;
}

double RelativeError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return (analytic - numeric).norm() / std::max(1e-12, analytic.norm() + numeric.norm());
}

// The direct definition of a convolution (PyTorch's Conv2d, zero padding).
Eigen::MatrixXd DirectConv(const AffineLayer::ConvShape& s, const Eigen::VectorXd& params,
                           const Eigen::MatrixXd& x) {
  const int out = (s.in_size + 2 * s.padding - s.kernel) / s.stride + 1;
  const int weights = s.out_channels * s.in_channels * s.kernel * s.kernel;
  Eigen::MatrixXd y(s.out_channels * out * out, x.cols());
  for (int b = 0; b < x.cols(); ++b)
    for (int co = 0; co < s.out_channels; ++co)
      for (int oy = 0; oy < out; ++oy)
        for (int ox = 0; ox < out; ++ox) {
          double sum = params[weights + co];
          for (int ci = 0; ci < s.in_channels; ++ci)
            for (int ky = 0; ky < s.kernel; ++ky)
              for (int kx = 0; kx < s.kernel; ++kx) {
                const int iy = oy * s.stride - s.padding + ky, ix = ox * s.stride - s.padding + kx;
                if (iy < 0 || ix < 0 || iy >= s.in_size || ix >= s.in_size) continue;
                sum += params[((co * s.in_channels + ci) * s.kernel + ky) * s.kernel + kx] *
                       x((ci * s.in_size + iy) * s.in_size + ix, b);
              }
          y((co * out + oy) * out + ox, b) = sum;
        }
  return y;
}

TEST(AffineLayer, ConvolutionMatchesItsDefinition) {
  SplitMix64 rng(1);
  for (const AffineLayer::ConvShape s :
       {AffineLayer::ConvShape{7, 32, 3, 2, 1, 4}, AffineLayer::ConvShape{32, 64, 3, 2, 1, 2},
        AffineLayer::ConvShape{2, 3, 3, 1, 1, 5}}) {
    const AffineLayer conv = AffineLayer::Conv(s);
    const Eigen::VectorXd params = Random(conv.num_parameters(), 1, &rng);
    const Eigen::MatrixXd x = Random(conv.in_dim(), 3, &rng);
    EXPECT_LT((AffineLayer::Forward(conv.Assemble(params), x) - DirectConv(s, params, x)).norm(),
              1e-10);
  }
}

TEST(AffineLayer, TransposedConvolutionIsTheAdjointOfConvolution) {
  SplitMix64 rng(2);
  // ConvTranspose(64 -> 32, 1x1 -> 2x2) and ConvTranspose(32 -> 7, 2x2 -> 4x4)
  // against Conv(32 -> 64, 2x2 -> 1x1) and Conv(7 -> 32, 4x4 -> 2x2) with the
  // same kernels: A_transposed = A_convᵀ.
  for (const auto& [t, c] : {std::pair{AffineLayer::ConvShape{64, 32, 4, 2, 1, 1},
                                       AffineLayer::ConvShape{32, 64, 4, 2, 1, 2}},
                             std::pair{AffineLayer::ConvShape{32, 7, 4, 2, 1, 2},
                                       AffineLayer::ConvShape{7, 32, 4, 2, 1, 4}}}) {
    const AffineLayer transposed = AffineLayer::ConvTranspose(t);
    const AffineLayer conv = AffineLayer::Conv(c);
    ASSERT_EQ(transposed.num_weights(), conv.num_weights());
    Eigen::VectorXd tp = Random(transposed.num_parameters(), 1, &rng);
    Eigen::VectorXd cp = Eigen::VectorXd::Zero(conv.num_parameters());
    cp.head(conv.num_weights()) = tp.head(transposed.num_weights());
    EXPECT_EQ(transposed.Assemble(tp).matrix, conv.Assemble(cp).matrix.transpose());
  }
}

TEST(AffineLayer, TransposedConvolutionSpreadsAnImpulseAsTheKernel) {
  // One input channel, one output channel, 2x2 -> 4x4: the impulse at input
  // (1, 1) lands on output (2·1 − 1 + ky, 2·1 − 1 + kx), the kernel cropped to 3x3.
  const AffineLayer t = AffineLayer::ConvTranspose({1, 1, 4, 2, 1, 2});
  Eigen::VectorXd params(17);
  for (int i = 0; i < 16; ++i) params[i] = i + 1;
  params[16] = 0.0;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  x[3] = 1.0;
  const Eigen::VectorXd y = AffineLayer::Forward(t.Assemble(params), x);
  ASSERT_EQ(y.size(), 16);
  for (int oy = 0; oy < 4; ++oy)
    for (int ox = 0; ox < 4; ++ox) {
      const int ky = oy - 1, kx = ox - 1;
      EXPECT_EQ(y[oy * 4 + ox], ky >= 0 && kx >= 0 ? params[ky * 4 + kx] : 0.0) << oy << "," << ox;
    }
}

TEST(AffineLayer, RejectsShapesThatDoNotFit) {
  EXPECT_THROW(AffineLayer::Conv({7, 32, 7, 2, 1, 4}), InvalidArgument);  // kernel wider than 4 + 2
  EXPECT_THROW(AffineLayer::Conv({0, 32, 3, 2, 1, 4}), InvalidArgument);
  EXPECT_THROW(AffineLayer::ConvTranspose({1, 1, 1, 1, 1, 1}), InvalidArgument);  // no output
  const AffineLayer linear = AffineLayer::Linear(3, 2);
  EXPECT_THROW(linear.Assemble(Eigen::VectorXd::Zero(7)), InvalidArgument);
  EXPECT_THROW(
      AffineLayer::Forward(linear.Assemble(Eigen::VectorXd::Zero(8)), Eigen::MatrixXd::Zero(4, 1)),
      InvalidArgument);
}

// Backward of L = Σ R ⊙ layer(x) against central differences, in the
// parameters and in the input.
void CheckAffineBackward(const AffineLayer& layer, uint64_t seed) {
  SplitMix64 rng(seed);
  const Eigen::VectorXd params = Random(layer.num_parameters(), 1, &rng);
  const Eigen::MatrixXd x = Random(layer.in_dim(), 3, &rng);
  const Eigen::MatrixXd r = Random(layer.out_dim(), 3, &rng);
  const AffineLayer::Dense dense = layer.Assemble(params);
  Eigen::VectorXd d_params = Eigen::VectorXd::Zero(layer.num_parameters());
  const Eigen::MatrixXd d_x = layer.Backward(dense, x, r, d_params);

  const auto loss_of_params = [&](const Eigen::MatrixXd& p) {
    return (r.array() * AffineLayer::Forward(layer.Assemble(p.col(0)), x).array()).sum();
  };
  const auto loss_of_input = [&](const Eigen::MatrixXd& xx) {
    return (r.array() * AffineLayer::Forward(dense, xx).array()).sum();
  };
  EXPECT_LT(RelativeError(d_params, NumericGradient(loss_of_params, params)), 1e-7);
  EXPECT_LT(RelativeError(d_x, NumericGradient(loss_of_input, x)), 1e-7);
}

TEST(AffineLayer, LinearBackwardMatchesFiniteDifferences) {
  CheckAffineBackward(AffineLayer::Linear(6, 4), 3);
}

TEST(AffineLayer, ConvolutionBackwardMatchesFiniteDifferences) {
  CheckAffineBackward(AffineLayer::Conv({3, 4, 3, 2, 1, 4}),
                      4);  // the VAE's first shape, fewer channels
  CheckAffineBackward(AffineLayer::Conv({4, 5, 3, 2, 1, 2}), 5);  // its second
}

TEST(AffineLayer, TransposedConvolutionBackwardMatchesFiniteDifferences) {
  CheckAffineBackward(AffineLayer::ConvTranspose({5, 4, 4, 2, 1, 1}), 6);
  CheckAffineBackward(AffineLayer::ConvTranspose({4, 3, 4, 2, 1, 2}), 7);
}

TEST(AffineLayer, BackwardAccumulatesIntoTheGradient) {
  // The two heads of the encoder add into one gradient vector.
  const AffineLayer layer = AffineLayer::Linear(2, 1);
  const AffineLayer::Dense dense = layer.Assemble(Eigen::Vector3d(1, 2, 3));
  Eigen::VectorXd g = Eigen::Vector3d(10, 20, 30);
  layer.Backward(dense, Eigen::Vector2d(4, 5), Eigen::VectorXd::Constant(1, 2.0), g);
  EXPECT_EQ(g, Eigen::Vector3d(18, 30, 32));
}

TEST(Relu, BackwardMatchesFiniteDifferences) {
  SplitMix64 rng(8);
  Eigen::MatrixXd x = Random(5, 4, &rng);
  x = x.array() + x.array().sign() * 0.1;  // keep every entry off the kink
  const Eigen::MatrixXd r = Random(5, 4, &rng);
  const auto f = [&](const Eigen::MatrixXd& xx) { return (r.array() * Relu(xx).array()).sum(); };
  EXPECT_LT(RelativeError(ReluBackward(x, r), NumericGradient(f, x)), 1e-8);
  EXPECT_EQ(Relu(x).minCoeff(), 0.0);
}

TEST(SigmoidCrossEntropy, MatchesTheDefinitionAndItsGradient) {
  SplitMix64 rng(9);
  const Eigen::MatrixXd logits = Random(6, 3, &rng, 4.0);
  Eigen::MatrixXd targets = Random(6, 3, &rng).array().abs();
  targets(0, 0) = 0.0;
  targets(1, 0) = 1.0;
  const Eigen::ArrayXXd p = Sigmoid(logits).array();
  const double direct =
      -(targets.array() * p.log() + (1.0 - targets.array()) * (1.0 - p).log()).sum();
  Eigen::MatrixXd d_logits;
  EXPECT_NEAR(SigmoidCrossEntropy(logits, targets, &d_logits), direct, 1e-10);
  const auto f = [&](const Eigen::MatrixXd& l) { return SigmoidCrossEntropy(l, targets); };
  EXPECT_LT(RelativeError(d_logits, NumericGradient(f, logits)), 1e-8);
}

TEST(SigmoidCrossEntropy, StaysFiniteForSaturatedLogits) {
  Eigen::MatrixXd logits(2, 1), targets(2, 1);
  logits << 800.0, -800.0;
  targets << 0.0, 1.0;
  EXPECT_NEAR(SigmoidCrossEntropy(logits, targets), 1600.0, 1e-9);
}

TEST(GaussianKl, IsZeroAtThePriorAndMatchesItsGradient) {
  EXPECT_EQ(GaussianKl(Eigen::MatrixXd::Zero(3, 2), Eigen::MatrixXd::Zero(3, 2)), 0.0);
  // One dimension, μ = 1, σ² = e: −½(1 + 1 − 1 − e).
  EXPECT_NEAR(GaussianKl(Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1)),
              0.5 * (std::exp(1.0) - 1.0), 1e-12);
  SplitMix64 rng(10);
  const Eigen::MatrixXd mean = Random(4, 3, &rng), log_variance = Random(4, 3, &rng);
  Eigen::MatrixXd d_mean, d_log_variance;
  GaussianKl(mean, log_variance, &d_mean, &d_log_variance);
  EXPECT_LT(
      RelativeError(
          d_mean, NumericGradient(
                      [&](const Eigen::MatrixXd& m) { return GaussianKl(m, log_variance); }, mean)),
      1e-8);
  EXPECT_LT(
      RelativeError(d_log_variance,
                    NumericGradient([&](const Eigen::MatrixXd& lv) { return GaussianKl(mean, lv); },
                                    log_variance)),
      1e-8);
}

TEST(Reparameterize, BackwardMatchesFiniteDifferences) {
  SplitMix64 rng(11);
  const Eigen::MatrixXd mean = Random(4, 3, &rng), log_variance = Random(4, 3, &rng),
                        epsilon = Random(4, 3, &rng), r = Random(4, 3, &rng);
  // z = μ + σ ε elementwise.
  EXPECT_NEAR(Reparameterize(mean, log_variance, epsilon)(2, 1),
              mean(2, 1) + std::exp(0.5 * log_variance(2, 1)) * epsilon(2, 1), 1e-15);
  Eigen::MatrixXd d_mean = Eigen::MatrixXd::Zero(4, 3),
                  d_log_variance = Eigen::MatrixXd::Zero(4, 3);
  ReparameterizeBackward(log_variance, epsilon, r, &d_mean, &d_log_variance);
  const auto f_mean = [&](const Eigen::MatrixXd& m) {
    return (r.array() * Reparameterize(m, log_variance, epsilon).array()).sum();
  };
  const auto f_log_variance = [&](const Eigen::MatrixXd& lv) {
    return (r.array() * Reparameterize(mean, lv, epsilon).array()).sum();
  };
  EXPECT_LT(RelativeError(d_mean, NumericGradient(f_mean, mean)), 1e-8);
  EXPECT_LT(RelativeError(d_log_variance, NumericGradient(f_log_variance, log_variance)), 1e-8);
}

}  // namespace
}  // namespace cred
