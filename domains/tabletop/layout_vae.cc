#include "domains/tabletop/layout_vae.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <numeric>
#include <utility>

#include "common/check.h"
#include "common/splitmix.h"

namespace cred {

namespace {

// Layers in file order.
enum Layer { kConv1 = 0, kConv2, kMeanHead, kLogVarianceHead, kDecoderLinear, kDeconv1, kDeconv2 };

constexpr char kMagic[8] = {'C', 'R', 'E', 'D', 'L', 'V', 'A', 'E'};
constexpr uint32_t kFormatVersion = 1;
constexpr size_t kHeaderBytes = 20;
constexpr int kMaxLatentDim = 1024;

std::vector<AffineLayer> BuildLayers(int latent_dim) {
  using Shape = AffineLayer::ConvShape;
  std::vector<AffineLayer> layers;
  layers.push_back(AffineLayer::Conv(Shape{kTabletopObjects, 32, 3, 2, 1, kTabletopGridSize}));
  layers.push_back(AffineLayer::Conv(Shape{32, 64, 3, 2, 1, 2}));
  layers.push_back(AffineLayer::Linear(64, latent_dim));
  layers.push_back(AffineLayer::Linear(64, latent_dim));
  layers.push_back(AffineLayer::Linear(latent_dim, 64));
  layers.push_back(AffineLayer::ConvTranspose(Shape{64, 32, 4, 2, 1, 1}));
  layers.push_back(AffineLayer::ConvTranspose(Shape{32, kTabletopObjects, 4, 2, 1, 2}));
  return layers;
}

void PutU32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

uint32_t GetU32(const std::string& in, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<uint32_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
  return v;
}

// The occupancies of layouts, one column each.
Eigen::MatrixXd Occupancies(const std::vector<TabletopLayout>& layouts) {
  Eigen::MatrixXd x(kTabletopOccupancySize, static_cast<Eigen::Index>(layouts.size()));
  for (size_t i = 0; i < layouts.size(); ++i)
    x.col(static_cast<Eigen::Index>(i)) = LayoutOccupancy(layouts[i]);
  return x;
}

Eigen::MatrixXd NormalNoise(int rows, int cols, SplitMix64* rng) {
  Eigen::MatrixXd noise(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) noise(r, c) = rng->Normal();
  return noise;
}

}  // namespace

LayoutVae::LayoutVae(int latent_dim) : latent_dim_(latent_dim) {
  CRED_CHECK_ARG(latent_dim >= 1 && latent_dim <= kMaxLatentDim,
                 "latent dimension " << latent_dim << " outside [1, " << kMaxLatentDim << "]");
  layers_ = BuildLayers(latent_dim);
  int offset = 0;
  for (const AffineLayer& layer : layers_) {
    offsets_.push_back(offset);
    offset += layer.num_parameters();
  }
  parameters_ = Eigen::VectorXd::Zero(offset);
}

LayoutVae::LayoutVae(const Options& options) : LayoutVae(options.latent_dim) {
  SplitMix64 rng(options.seed);
  Eigen::VectorXd initial(num_parameters());
  for (size_t l = 0; l < layers_.size(); ++l) {
    const double bound = layers_[l].init_bound();
    for (int i = 0; i < layers_[l].num_parameters(); ++i)
      initial[offsets_[l] + i] = bound * (2.0 * rng.Uniform() - 1.0);
  }
  SetParameters(initial);
}

void LayoutVae::SetParameters(const Eigen::VectorXd& parameters) {
  CRED_CHECK_ARG(parameters.size() == parameters_.size(),
                 parameters.size() << " parameters for a VAE of " << parameters_.size());
  CRED_CHECK_ARG(parameters.allFinite(), "parameters hold NaN or Inf");
  parameters_ = parameters;
  dense_.clear();
  for (size_t l = 0; l < layers_.size(); ++l)
    dense_.push_back(
        layers_[l].Assemble(parameters_.segment(offsets_[l], layers_[l].num_parameters())));
}

LayoutVae LayoutVae::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  CRED_CHECK_ARG(in.good(), "cannot open layout VAE weights '" << path << "'");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CRED_CHECK_ARG(!in.bad(), "cannot read layout VAE weights '" << path << "'");
  CRED_CHECK_ARG(bytes.size() >= kHeaderBytes, "'" << path << "' is truncated: " << bytes.size()
                                                   << " bytes, the header alone is "
                                                   << kHeaderBytes);
  CRED_CHECK_ARG(std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) == 0,
                 "'" << path << "' is not a layout VAE weights file (wrong magic)");
  const uint32_t version = GetU32(bytes, 8);
  CRED_CHECK_ARG(version == kFormatVersion, "'" << path << "' has format version " << version
                                                << "; this build reads version " << kFormatVersion);
  const uint32_t latent_dim = GetU32(bytes, 12);
  CRED_CHECK_ARG(latent_dim >= 1 && latent_dim <= static_cast<uint32_t>(kMaxLatentDim),
                 "'" << path << "' has latent dimension " << latent_dim << ", outside [1, "
                     << kMaxLatentDim << "]");
  LayoutVae vae(static_cast<int>(latent_dim));
  const uint32_t count = GetU32(bytes, 16);
  CRED_CHECK_ARG(count == static_cast<uint32_t>(vae.num_parameters()),
                 "'" << path << "' holds " << count << " parameters; a VAE with latent dimension "
                     << latent_dim << " has " << vae.num_parameters());
  const size_t expected = kHeaderBytes + 4 * static_cast<size_t>(count);
  CRED_CHECK_ARG(bytes.size() >= expected, "'" << path << "' is truncated: " << bytes.size()
                                               << " bytes, expected " << expected);
  CRED_CHECK_ARG(bytes.size() == expected, "'" << path << "' has " << bytes.size() - expected
                                               << " trailing bytes after the " << count
                                               << " parameters");
  Eigen::VectorXd parameters(count);
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t bits = GetU32(bytes, kHeaderBytes + 4 * static_cast<size_t>(i));
    float value;
    std::memcpy(&value, &bits, sizeof(value));
    CRED_CHECK_ARG(std::isfinite(value), "'" << path << "' parameter " << i << " is " << value);
    parameters[i] = value;
  }
  vae.SetParameters(parameters);
  return vae;
}

void LayoutVae::Save(const std::string& path) const {
  std::string bytes(kMagic, sizeof(kMagic));
  PutU32(&bytes, kFormatVersion);
  PutU32(&bytes, static_cast<uint32_t>(latent_dim_));
  PutU32(&bytes, static_cast<uint32_t>(parameters_.size()));
  for (Eigen::Index i = 0; i < parameters_.size(); ++i) {
    const float value = static_cast<float>(parameters_[i]);
    uint32_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    PutU32(&bytes, bits);
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  CRED_CHECK_ARG(out.good(), "cannot open '" << path << "' for writing");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  CRED_CHECK_ARG(out.good(), "writing '" << path << "' failed");
}

LayoutVae::Encoding LayoutVae::Encode(const Eigen::VectorXd& occupancy) const {
  CRED_CHECK_ARG(
      occupancy.size() == kTabletopOccupancySize,
      "occupancy has " << occupancy.size() << " entries, expected " << kTabletopOccupancySize);
  CRED_CHECK_ARG(occupancy.allFinite(), "occupancy holds NaN or Inf");
  const Eigen::MatrixXd h1 = Relu(AffineLayer::Forward(dense_[kConv1], occupancy));
  const Eigen::MatrixXd h2 = Relu(AffineLayer::Forward(dense_[kConv2], h1));
  Encoding encoding;
  encoding.mean = AffineLayer::Forward(dense_[kMeanHead], h2);
  encoding.log_variance = AffineLayer::Forward(dense_[kLogVarianceHead], h2);
  return encoding;
}

Eigen::VectorXd LayoutVae::Decode(const Eigen::VectorXd& z) const {
  CRED_CHECK_ARG(z.size() == latent_dim_,
                 "z has " << z.size() << " entries, expected " << latent_dim_);
  CRED_CHECK_ARG(z.allFinite(), "z holds NaN or Inf");
  const Eigen::MatrixXd h4 = Relu(AffineLayer::Forward(dense_[kDecoderLinear], z));
  const Eigen::MatrixXd h5 = Relu(AffineLayer::Forward(dense_[kDeconv1], h4));
  return Sigmoid(AffineLayer::Forward(dense_[kDeconv2], h5));
}

TabletopLayout LayoutVae::DecodeLayout(const Eigen::VectorXd& z) const {
  return AssignLayout(Decode(z));
}

LayoutVae::Loss LayoutVae::Evaluate(const Eigen::MatrixXd& occupancies,
                                    const Eigen::MatrixXd& epsilon, double beta_kl,
                                    Eigen::VectorXd* gradient) const {
  const Eigen::Index batch = occupancies.cols();
  CRED_CHECK_ARG(occupancies.rows() == kTabletopOccupancySize && batch > 0,
                 "occupancies are " << occupancies.rows() << "x" << batch << ", expected "
                                    << kTabletopOccupancySize << " rows and at least one column");
  CRED_CHECK_ARG(epsilon.rows() == latent_dim_ && epsilon.cols() == batch,
                 "noise is " << epsilon.rows() << "x" << epsilon.cols() << ", expected "
                             << latent_dim_ << "x" << batch);
  CRED_CHECK_ARG(occupancies.allFinite() && epsilon.allFinite(),
                 "occupancies or noise hold NaN or Inf");
  CRED_CHECK_ARG(std::isfinite(beta_kl) && beta_kl >= 0.0,
                 "beta_kl " << beta_kl << " must be finite and >= 0");

  // Forward, keeping every layer's input for the backward pass.
  const Eigen::MatrixXd a1 = AffineLayer::Forward(dense_[kConv1], occupancies);
  const Eigen::MatrixXd h1 = Relu(a1);
  const Eigen::MatrixXd a2 = AffineLayer::Forward(dense_[kConv2], h1);
  const Eigen::MatrixXd h2 = Relu(a2);
  const Eigen::MatrixXd mean = AffineLayer::Forward(dense_[kMeanHead], h2);
  const Eigen::MatrixXd log_variance = AffineLayer::Forward(dense_[kLogVarianceHead], h2);
  const Eigen::MatrixXd z = Reparameterize(mean, log_variance, epsilon);
  const Eigen::MatrixXd a4 = AffineLayer::Forward(dense_[kDecoderLinear], z);
  const Eigen::MatrixXd h4 = Relu(a4);
  const Eigen::MatrixXd a5 = AffineLayer::Forward(dense_[kDeconv1], h4);
  const Eigen::MatrixXd h5 = Relu(a5);
  const Eigen::MatrixXd logits = AffineLayer::Forward(dense_[kDeconv2], h5);

  const double scale = 1.0 / static_cast<double>(batch);
  Eigen::MatrixXd d_logits, d_mean, d_log_variance;
  Loss loss;
  loss.reconstruction =
      scale * SigmoidCrossEntropy(logits, occupancies, gradient ? &d_logits : nullptr);
  loss.kl = scale * GaussianKl(mean, log_variance, gradient ? &d_mean : nullptr,
                               gradient ? &d_log_variance : nullptr);
  loss.total = loss.reconstruction + beta_kl * loss.kl;
  if (!gradient) return loss;

  gradient->setZero(num_parameters());
  auto slice = [&](Layer l) { return gradient->segment(offsets_[l], layers_[l].num_parameters()); };
  d_logits *= scale;
  d_mean *= beta_kl * scale;
  d_log_variance *= beta_kl * scale;
  const Eigen::MatrixXd d_h5 =
      layers_[kDeconv2].Backward(dense_[kDeconv2], h5, d_logits, slice(kDeconv2));
  const Eigen::MatrixXd d_h4 =
      layers_[kDeconv1].Backward(dense_[kDeconv1], h4, ReluBackward(a5, d_h5), slice(kDeconv1));
  const Eigen::MatrixXd d_z = layers_[kDecoderLinear].Backward(
      dense_[kDecoderLinear], z, ReluBackward(a4, d_h4), slice(kDecoderLinear));
  ReparameterizeBackward(log_variance, epsilon, d_z, &d_mean, &d_log_variance);
  const Eigen::MatrixXd d_h2 =
      layers_[kMeanHead].Backward(dense_[kMeanHead], h2, d_mean, slice(kMeanHead)) +
      layers_[kLogVarianceHead].Backward(dense_[kLogVarianceHead], h2, d_log_variance,
                                         slice(kLogVarianceHead));
  const Eigen::MatrixXd d_h1 =
      layers_[kConv2].Backward(dense_[kConv2], h1, ReluBackward(a2, d_h2), slice(kConv2));
  layers_[kConv1].Backward(dense_[kConv1], occupancies, ReluBackward(a1, d_h1), slice(kConv1));
  return loss;
}

std::string DefaultLayoutVaePath() {
  return std::string(CRED_TABLETOP_DATA_DIR) + "/layout_vae.bin";
}

uint64_t TrainingLayoutSeed(uint64_t seed, int64_t index) {
  CRED_CHECK_ARG(seed < (uint64_t{1} << 31), "training seed " << seed << " must be below 2^31");
  CRED_CHECK_ARG(index >= 0 && index < (int64_t{1} << 32),
                 "training layout index " << index << " outside [0, 2^32)");
  return (seed << 32) | static_cast<uint64_t>(index);
}

uint64_t HeldOutLayoutSeed(int64_t index) {
  CRED_CHECK_ARG(index >= 0 && index < (int64_t{1} << 62),
                 "held-out layout index " << index << " outside [0, 2^62)");
  return (uint64_t{1} << 63) + static_cast<uint64_t>(index);
}

std::vector<TabletopLayout> HeldOutLayouts(int count) {
  CRED_CHECK_ARG(count >= 0, "held-out layout count " << count << " is negative");
  std::vector<TabletopLayout> layouts;
  layouts.reserve(count);
  for (int j = 0; j < count; ++j) layouts.push_back(RandomLayout(HeldOutLayoutSeed(j)));
  return layouts;
}

LayoutVaeAccuracy ReconstructionAccuracy(const LayoutVae& vae,
                                         const std::vector<TabletopLayout>& layouts) {
  CRED_CHECK_ARG(!layouts.empty(), "no layouts to reconstruct");
  int64_t cells_right = 0, objects_right = 0, layouts_right = 0;
  for (const TabletopLayout& layout : layouts) {
    const Eigen::VectorXd occupancy = LayoutOccupancy(layout);
    const Eigen::VectorXd p = vae.Decode(vae.Encode(occupancy).mean);
    for (int i = 0; i < kTabletopOccupancySize; ++i)
      cells_right += (p[i] > 0.5) == (occupancy[i] > 0.5);
    const TabletopLayout decoded = AssignLayout(p);
    for (int o = 0; o < kTabletopObjects; ++o) objects_right += decoded.cell[o] == layout.cell[o];
    layouts_right += decoded == layout;
  }
  const double n = static_cast<double>(layouts.size());
  return {cells_right / (n * kTabletopOccupancySize), objects_right / (n * kTabletopObjects),
          layouts_right / n};
}

LayoutVaeTrainer::LayoutVaeTrainer(const Options& options) : options_(options) {
  CRED_CHECK_ARG(options.layouts > 0, "layouts " << options.layouts << " must be positive");
  CRED_CHECK_ARG(options.held_out_layouts > 0,
                 "held_out_layouts " << options.held_out_layouts << " must be positive");
  CRED_CHECK_ARG(options.epochs > 0, "epochs " << options.epochs << " must be positive");
  CRED_CHECK_ARG(options.batch_size > 0 && options.batch_size <= options.layouts,
                 "batch_size " << options.batch_size
                               << " must be in [1, layouts = " << options.layouts << "]");
  CRED_CHECK_ARG(std::isfinite(options.learning_rate) && options.learning_rate > 0.0 &&
                     std::isfinite(options.final_learning_rate) &&
                     options.final_learning_rate > 0.0,
                 "learning rates " << options.learning_rate << " -> " << options.final_learning_rate
                                   << " must be positive");
  CRED_CHECK_ARG(std::isfinite(options.beta_kl) && options.beta_kl >= 0.0,
                 "beta_kl " << options.beta_kl << " must be finite and >= 0");
  TrainingLayoutSeed(options.seed, options.layouts - 1);  // checks the seed range
}

LayoutVaeTrainer::Summary LayoutVaeTrainer::Train(
    LayoutVae* vae, const std::function<void(const EpochReport&)>& progress) const {
  CRED_CHECK_ARG(vae != nullptr, "no VAE to train");
  const auto start = std::chrono::steady_clock::now();
  const Options& o = options_;

  std::vector<TabletopLayout> training;
  training.reserve(o.layouts);
  for (int i = 0; i < o.layouts; ++i)
    training.push_back(RandomLayout(TrainingLayoutSeed(o.seed, i)));
  const Eigen::MatrixXd x = Occupancies(training);
  const std::vector<TabletopLayout> held_out = HeldOutLayouts(o.held_out_layouts);
  const Eigen::MatrixXd x_held_out = Occupancies(held_out);

  // Separate streams, so the batch order does not shift the noise.
  SplitMix64 order_rng(StreamSeed(o.seed, 0));
  SplitMix64 noise_rng(StreamSeed(o.seed, 1));
  SplitMix64 held_out_noise_rng(StreamSeed(o.seed, 2));
  const Eigen::MatrixXd held_out_noise =
      NormalNoise(vae->latent_dim(), o.held_out_layouts, &held_out_noise_rng);

  Summary summary;
  summary.initial_held_out = vae->Evaluate(x_held_out, held_out_noise, o.beta_kl);

  // Adam (Kingma & Ba 2015) with the usual β₁ = 0.9, β₂ = 0.999, ε = 1e-8.
  const double beta1 = 0.9, beta2 = 0.999, adam_epsilon = 1e-8;
  const int n = vae->num_parameters();
  Eigen::VectorXd m = Eigen::VectorXd::Zero(n), v = Eigen::VectorXd::Zero(n), gradient(n);
  Eigen::VectorXd parameters = vae->parameters();
  const int batches =
      o.layouts / o.batch_size;  // the remainder of a shuffle waits for the next epoch
  const int64_t total_steps = static_cast<int64_t>(batches) * o.epochs;

  std::vector<int> order(o.layouts);
  std::iota(order.begin(), order.end(), 0);
  Eigen::MatrixXd batch_x(kTabletopOccupancySize, o.batch_size);
  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    for (int i = o.layouts - 1; i > 0; --i) std::swap(order[i], order[order_rng.Below(i + 1)]);
    LayoutVae::Loss train;
    for (int b = 0; b < batches; ++b) {
      for (int k = 0; k < o.batch_size; ++k) batch_x.col(k) = x.col(order[b * o.batch_size + k]);
      const Eigen::MatrixXd noise = NormalNoise(vae->latent_dim(), o.batch_size, &noise_rng);
      const LayoutVae::Loss loss = vae->Evaluate(batch_x, noise, o.beta_kl, &gradient);
      train.reconstruction += loss.reconstruction / batches;
      train.kl += loss.kl / batches;
      train.total += loss.total / batches;

      // Cosine decay from learning_rate to final_learning_rate over the run.
      const double progress_fraction =
          static_cast<double>(summary.steps) / static_cast<double>(total_steps);
      const double rate =
          o.final_learning_rate + 0.5 * (o.learning_rate - o.final_learning_rate) *
                                      (1.0 + std::cos(3.141592653589793 * progress_fraction));
      ++summary.steps;
      m = beta1 * m + (1.0 - beta1) * gradient;
      v = beta2 * v + (1.0 - beta2) * gradient.cwiseAbs2();
      const double correction1 = 1.0 - std::pow(beta1, static_cast<double>(summary.steps));
      const double correction2 = 1.0 - std::pow(beta2, static_cast<double>(summary.steps));
      parameters.array() -=
          rate * (m.array() / correction1) / ((v.array() / correction2).sqrt() + adam_epsilon);
      vae->SetParameters(parameters);
    }
    EpochReport report;
    report.epoch = epoch;
    report.train = train;
    report.held_out = vae->Evaluate(x_held_out, held_out_noise, o.beta_kl);
    report.accuracy = ReconstructionAccuracy(*vae, held_out);
    report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary.final = report;
    if (progress) progress(report);
  }
  return summary;
}

}  // namespace cred
