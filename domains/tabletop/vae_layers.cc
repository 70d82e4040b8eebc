#include "domains/tabletop/vae_layers.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/check.h"

namespace cred {

namespace {

void CheckShape(const AffineLayer::ConvShape& s) {
  CRED_CHECK_ARG(s.in_channels > 0 && s.out_channels > 0 && s.kernel > 0 && s.stride > 0 &&
                     s.padding >= 0 && s.in_size > 0,
                 "channels " << s.in_channels << " -> " << s.out_channels << ", kernel " << s.kernel
                             << ", stride " << s.stride << ", padding " << s.padding
                             << ", input size " << s.in_size
                             << ": all must be positive (padding non-negative)");
}

int MapIndex(int channel, int y, int x, int size) { return (channel * size + y) * size + x; }

}  // namespace

AffineLayer::AffineLayer(int in_dim, int out_dim, int out_channels, int num_weights,
                         std::vector<Tap> taps)
    : in_dim_(in_dim),
      out_dim_(out_dim),
      out_channels_(out_channels),
      num_weights_(num_weights),
      out_per_channel_(out_dim / out_channels),
      taps_(std::move(taps)) {
  std::vector<int> fan_in(out_dim, 0);
  for (const Tap& t : taps_) ++fan_in[t.out];
  init_bound_ =
      1.0 /
      std::sqrt(static_cast<double>(std::max(1, *std::max_element(fan_in.begin(), fan_in.end()))));
}

AffineLayer AffineLayer::Linear(int in, int out) {
  CRED_CHECK_ARG(in > 0 && out > 0,
                 "linear layer " << in << " -> " << out << ": sizes must be positive");
  std::vector<Tap> taps;
  taps.reserve(static_cast<size_t>(in) * out);
  for (int o = 0; o < out; ++o)
    for (int i = 0; i < in; ++i) taps.push_back({o, i, o * in + i});
  return AffineLayer(in, out, out, in * out, std::move(taps));
}

AffineLayer AffineLayer::Conv(const ConvShape& s) {
  CheckShape(s);
  const int span = s.in_size + 2 * s.padding - s.kernel;
  CRED_CHECK_ARG(span >= 0, "convolution kernel " << s.kernel << " is larger than the " << s.in_size
                                                  << "x" << s.in_size << " map padded by "
                                                  << s.padding);
  const int out_size = span / s.stride + 1;
  std::vector<Tap> taps;
  for (int co = 0; co < s.out_channels; ++co)
    for (int ci = 0; ci < s.in_channels; ++ci)
      for (int ky = 0; ky < s.kernel; ++ky)
        for (int kx = 0; kx < s.kernel; ++kx) {
          const int weight = ((co * s.in_channels + ci) * s.kernel + ky) * s.kernel + kx;
          for (int oy = 0; oy < out_size; ++oy)
            for (int ox = 0; ox < out_size; ++ox) {
              const int iy = oy * s.stride - s.padding + ky;
              const int ix = ox * s.stride - s.padding + kx;
              if (iy < 0 || iy >= s.in_size || ix < 0 || ix >= s.in_size) continue;  // zero padding
              taps.push_back(
                  {MapIndex(co, oy, ox, out_size), MapIndex(ci, iy, ix, s.in_size), weight});
            }
        }
  return AffineLayer(s.in_channels * s.in_size * s.in_size, s.out_channels * out_size * out_size,
                     s.out_channels, s.out_channels * s.in_channels * s.kernel * s.kernel,
                     std::move(taps));
}

AffineLayer AffineLayer::ConvTranspose(const ConvShape& s) {
  CheckShape(s);
  const int out_size = (s.in_size - 1) * s.stride - 2 * s.padding + s.kernel;
  CRED_CHECK_ARG(out_size > 0, "transposed convolution of a "
                                   << s.in_size << "x" << s.in_size << " map, kernel " << s.kernel
                                   << ", stride " << s.stride << ", padding " << s.padding
                                   << " has no output");
  std::vector<Tap> taps;
  for (int ci = 0; ci < s.in_channels; ++ci)
    for (int co = 0; co < s.out_channels; ++co)
      for (int ky = 0; ky < s.kernel; ++ky)
        for (int kx = 0; kx < s.kernel; ++kx) {
          const int weight = ((ci * s.out_channels + co) * s.kernel + ky) * s.kernel + kx;
          for (int iy = 0; iy < s.in_size; ++iy)
            for (int ix = 0; ix < s.in_size; ++ix) {
              const int oy = iy * s.stride - s.padding + ky;
              const int ox = ix * s.stride - s.padding + kx;
              if (oy < 0 || oy >= out_size || ox < 0 || ox >= out_size)
                continue;  // cropped by padding
              taps.push_back(
                  {MapIndex(co, oy, ox, out_size), MapIndex(ci, iy, ix, s.in_size), weight});
            }
        }
  return AffineLayer(s.in_channels * s.in_size * s.in_size, s.out_channels * out_size * out_size,
                     s.out_channels, s.in_channels * s.out_channels * s.kernel * s.kernel,
                     std::move(taps));
}

AffineLayer::Dense AffineLayer::Assemble(
    const Eigen::Ref<const Eigen::VectorXd>& parameters) const {
  CRED_CHECK_ARG(parameters.size() == num_parameters(),
                 parameters.size() << " parameters for a layer of " << num_parameters());
  Dense dense;
  dense.matrix = Eigen::MatrixXd::Zero(out_dim_, in_dim_);
  for (const Tap& t : taps_) dense.matrix(t.out, t.in) += parameters[t.weight];
  dense.bias.resize(out_dim_);
  for (int o = 0; o < out_dim_; ++o)
    dense.bias[o] = parameters[num_weights_ + o / out_per_channel_];
  return dense;
}

Eigen::MatrixXd AffineLayer::Forward(const Dense& dense, const Eigen::MatrixXd& x) {
  CRED_CHECK_ARG(x.rows() == dense.matrix.cols(),
                 "input of " << x.rows() << " rows for a layer taking " << dense.matrix.cols());
  Eigen::MatrixXd y = dense.matrix * x;
  y.colwise() += dense.bias;
  return y;
}

Eigen::MatrixXd AffineLayer::Backward(const Dense& dense, const Eigen::MatrixXd& x,
                                      const Eigen::MatrixXd& dy,
                                      Eigen::Ref<Eigen::VectorXd> parameter_gradient) const {
  CRED_CHECK_ARG(x.rows() == in_dim_ && dy.rows() == out_dim_ && x.cols() == dy.cols(),
                 "backward pass with input "
                     << x.rows() << "x" << x.cols() << " and output gradient " << dy.rows() << "x"
                     << dy.cols() << " for a layer " << in_dim_ << " -> " << out_dim_);
  CRED_CHECK_ARG(parameter_gradient.size() == num_parameters(),
                 parameter_gradient.size()
                     << " gradient entries for a layer of " << num_parameters());
  const Eigen::MatrixXd d_matrix = dy * x.transpose();
  for (const Tap& t : taps_) parameter_gradient[t.weight] += d_matrix(t.out, t.in);
  const Eigen::VectorXd d_bias = dy.rowwise().sum();
  for (int o = 0; o < out_dim_; ++o)
    parameter_gradient[num_weights_ + o / out_per_channel_] += d_bias[o];
  return dense.matrix.transpose() * dy;
}

Eigen::MatrixXd Relu(const Eigen::MatrixXd& x) { return x.cwiseMax(0.0); }

Eigen::MatrixXd ReluBackward(const Eigen::MatrixXd& x, const Eigen::MatrixXd& dy) {
  CRED_CHECK_ARG(x.rows() == dy.rows() && x.cols() == dy.cols(),
                 "ReLU input and gradient shapes differ");
  return (x.array() > 0.0).select(dy, 0.0);
}

Eigen::MatrixXd Sigmoid(const Eigen::MatrixXd& logits) {
  return (1.0 + (-logits.array()).exp()).inverse().matrix();
}

double SigmoidCrossEntropy(const Eigen::MatrixXd& logits, const Eigen::MatrixXd& targets,
                           Eigen::MatrixXd* d_logits) {
  CRED_CHECK_ARG(logits.rows() == targets.rows() && logits.cols() == targets.cols(),
                 "logits " << logits.rows() << "x" << logits.cols() << " and targets "
                           << targets.rows() << "x" << targets.cols() << " differ in shape");
  // −t log σ(l) − (1 − t) log(1 − σ(l)) = max(l, 0) − t·l + log(1 + e^−|l|).
  const auto l = logits.array();
  const double loss = (l.max(0.0) - targets.array() * l + (-l.abs()).exp().log1p()).sum();
  if (d_logits) *d_logits = Sigmoid(logits) - targets;
  return loss;
}

double GaussianKl(const Eigen::MatrixXd& mean, const Eigen::MatrixXd& log_variance,
                  Eigen::MatrixXd* d_mean, Eigen::MatrixXd* d_log_variance) {
  CRED_CHECK_ARG(mean.rows() == log_variance.rows() && mean.cols() == log_variance.cols(),
                 "mean and log-variance shapes differ");
  const auto variance = log_variance.array().exp();
  const double kl = -0.5 * (1.0 + log_variance.array() - mean.array().square() - variance).sum();
  if (d_mean) *d_mean = mean;
  if (d_log_variance) *d_log_variance = (0.5 * (variance - 1.0)).matrix();
  return kl;
}

Eigen::MatrixXd Reparameterize(const Eigen::MatrixXd& mean, const Eigen::MatrixXd& log_variance,
                               const Eigen::MatrixXd& epsilon) {
  CRED_CHECK_ARG(mean.rows() == log_variance.rows() && mean.cols() == log_variance.cols() &&
                     mean.rows() == epsilon.rows() && mean.cols() == epsilon.cols(),
                 "mean, log-variance and noise shapes differ");
  return (mean.array() + (0.5 * log_variance.array()).exp() * epsilon.array()).matrix();
}

void ReparameterizeBackward(const Eigen::MatrixXd& log_variance, const Eigen::MatrixXd& epsilon,
                            const Eigen::MatrixXd& dz, Eigen::MatrixXd* d_mean,
                            Eigen::MatrixXd* d_log_variance) {
  CRED_CHECK_ARG(d_mean && d_log_variance, "gradient outputs are required");
  CRED_CHECK_ARG(log_variance.rows() == dz.rows() && log_variance.cols() == dz.cols() &&
                     epsilon.rows() == dz.rows() && epsilon.cols() == dz.cols() &&
                     d_mean->rows() == dz.rows() && d_mean->cols() == dz.cols() &&
                     d_log_variance->rows() == dz.rows() && d_log_variance->cols() == dz.cols(),
                 "reparameterisation gradient shapes differ");
  *d_mean += dz;
  d_log_variance->array() +=
      dz.array() * epsilon.array() * 0.5 * (0.5 * log_variance.array()).exp();
}

}  // namespace cred
