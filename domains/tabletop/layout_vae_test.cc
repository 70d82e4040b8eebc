#include "domains/tabletop/layout_vae.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "common/check.h"
#include "common/testing/temp_dir.h"
#include "common/splitmix.h"

namespace cred {
namespace {

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

Eigen::MatrixXd Normal(int rows, int cols, SplitMix64* rng) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = rng->Normal();
  return m;
}

// Expects InvalidArgument whose message contains every one of `parts`.
template <typename F>
void ExpectInvalid(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    for (const std::string& part : parts)
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

const LayoutVae& Trained() {
  static const LayoutVae vae = LayoutVae::Load(DefaultLayoutVaePath());
  return vae;
}

TEST(LayoutVae, LossGradientMatchesFiniteDifferences) {
  LayoutVae vae({20, 3});
  SplitMix64 rng(4);
  Eigen::MatrixXd x(kTabletopOccupancySize, 4);
  for (int b = 0; b < 4; ++b) x.col(b) = LayoutOccupancy(RandomLayout(100 + b));
  const Eigen::MatrixXd epsilon = Normal(20, 4, &rng);
  const double beta = 0.7;
  Eigen::VectorXd gradient;
  vae.Evaluate(x, epsilon, beta, &gradient);
  ASSERT_EQ(gradient.size(), vae.num_parameters());

  // Every layer, weights and biases: 600 coordinates spread over the
  // parameter vector, plus its last 20 (the output biases among them).
  std::vector<int> coordinates;
  const int n = vae.num_parameters();
  for (int k = 0; k < 600; ++k)
    coordinates.push_back(static_cast<int>(int64_t{k} * n / 600 + rng.Below(n / 600)));
  for (int k = n - 20; k < n; ++k) coordinates.push_back(k);
  Eigen::VectorXd analytic(coordinates.size()), numeric(coordinates.size());
  Eigen::VectorXd p = vae.parameters();
  const double h = 1e-5;
  LayoutVae probe = vae;
  for (size_t k = 0; k < coordinates.size(); ++k) {
    const int i = coordinates[k];
    const double saved = p[i];
    p[i] = saved + h;
    probe.SetParameters(p);
    const double up = probe.Evaluate(x, epsilon, beta).total;
    p[i] = saved - h;
    probe.SetParameters(p);
    const double down = probe.Evaluate(x, epsilon, beta).total;
    p[i] = saved;
    analytic[k] = gradient[i];
    numeric[k] = (up - down) / (2 * h);
  }
  EXPECT_GT(analytic.norm(), 1e-3);
  EXPECT_LT((analytic - numeric).norm() / (analytic.norm() + numeric.norm()), 1e-6);
  EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(LayoutVae, LossIsCrossEntropyPlusBetaKl) {
  const LayoutVae vae({20, 5});
  SplitMix64 rng(6);
  Eigen::MatrixXd x(kTabletopOccupancySize, 2);
  x.col(0) = LayoutOccupancy(RandomLayout(1));
  x.col(1) = LayoutOccupancy(RandomLayout(2));
  const Eigen::MatrixXd epsilon = Normal(20, 2, &rng);
  const LayoutVae::Loss loss = vae.Evaluate(x, epsilon, 0.25);
  EXPECT_NEAR(loss.total, loss.reconstruction + 0.25 * loss.kl, 1e-12);
  // With zero noise, z is the mean: the reconstruction is the cross-entropy of
  // Decode(Encode(x).mean), averaged over the batch.
  const LayoutVae::Loss noiseless = vae.Evaluate(x, Eigen::MatrixXd::Zero(20, 2), 0.25);
  double bce = 0.0;
  for (int b = 0; b < 2; ++b) {
    const Eigen::ArrayXd p = vae.Decode(vae.Encode(x.col(b)).mean).array();
    bce -= (x.col(b).array() * p.log() + (1.0 - x.col(b).array()) * (1.0 - p).log()).sum();
  }
  EXPECT_NEAR(noiseless.reconstruction, bce / 2, 1e-9);
  EXPECT_GT(loss.kl, 0.0);
}

TEST(LayoutVae, CommittedFileReconstructsHeldOutLayouts) {
  const LayoutVae& vae = Trained();
  ASSERT_EQ(vae.latent_dim(), 20);
  const std::vector<TabletopLayout> held_out = HeldOutLayouts(1000);
  const LayoutVaeAccuracy accuracy = ReconstructionAccuracy(vae, held_out);
  std::printf("held-out reconstruction of 1000 layouts: cell %.4f, object %.4f, layout %.4f\n",
              accuracy.cell, accuracy.object, accuracy.layout);
  RecordProperty("cell_accuracy", std::to_string(accuracy.cell));
  RecordProperty("object_accuracy", std::to_string(accuracy.object));
  RecordProperty("layout_accuracy", std::to_string(accuracy.layout));
  EXPECT_GE(accuracy.cell, 0.95);
  EXPECT_GE(accuracy.object, 0.95);
}

TEST(LayoutVae, HeldOutSeedsAreDisjointFromTrainingSeeds) {
  EXPECT_GE(HeldOutLayoutSeed(0), uint64_t{1} << 63);
  EXPECT_LT(TrainingLayoutSeed((uint64_t{1} << 31) - 1, (int64_t{1} << 32) - 1), uint64_t{1} << 63);
  EXPECT_THROW(TrainingLayoutSeed(uint64_t{1} << 31, 0), InvalidArgument);
  EXPECT_THROW(TrainingLayoutSeed(0, int64_t{1} << 32), InvalidArgument);
  EXPECT_EQ(HeldOutLayouts(3)[2], RandomLayout(HeldOutLayoutSeed(2)));
}

TEST(LayoutVae, EveryDecodedZIsAValidLayout) {
  const LayoutVae& vae = Trained();
  SplitMix64 rng(7);
  std::vector<Eigen::VectorXd> zs;
  for (int k = 0; k < 1000; ++k) zs.push_back(Normal(20, 1, &rng));
  // Corners of [−3, 3]²⁰: both all-equal ones and 1000 drawn at random.
  zs.push_back(Eigen::VectorXd::Constant(20, 3.0));
  zs.push_back(Eigen::VectorXd::Constant(20, -3.0));
  for (int k = 0; k < 1000; ++k) {
    Eigen::VectorXd z(20);
    for (int i = 0; i < 20; ++i) z[i] = rng.Below(2) ? 3.0 : -3.0;
    zs.push_back(z);
  }
  zs.push_back(Eigen::VectorXd::Constant(20, 1e3));  // far outside anything trained
  for (const Eigen::VectorXd& z : zs) {
    const Eigen::VectorXd p = vae.Decode(z);
    ASSERT_EQ(p.size(), kTabletopOccupancySize);
    ASSERT_TRUE(p.allFinite());
    ASSERT_GE(p.minCoeff(), 0.0);
    ASSERT_LE(p.maxCoeff(), 1.0);
    const TabletopLayout layout = vae.DecodeLayout(z);
    ASSERT_TRUE(IsValidLayout(layout)) << LayoutToString(layout);
  }
}

TEST(LayoutVae, PriorSamplesDecodeToManyDifferentLayouts) {
  // θ = z must move the objects: BO over z is pointless if the decoder
  // ignores it.
  const LayoutVae& vae = Trained();
  SplitMix64 rng(8);
  std::vector<std::array<int, kTabletopObjects>> seen;
  for (int k = 0; k < 200; ++k) {
    const TabletopLayout layout = vae.DecodeLayout(Normal(20, 1, &rng));
    if (std::find(seen.begin(), seen.end(), layout.cell) == seen.end()) seen.push_back(layout.cell);
  }
  EXPECT_GE(seen.size(), 190u);
}

TEST(LayoutVae, DecodingIsSafeFromManyThreads) {
  const LayoutVae& vae = Trained();
  SplitMix64 rng(9);
  const Eigen::MatrixXd zs = Normal(20, 64, &rng);
  std::vector<TabletopLayout> serial;
  for (int k = 0; k < zs.cols(); ++k) serial.push_back(vae.DecodeLayout(zs.col(k)));
  std::vector<std::vector<TabletopLayout>> parallel(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int repeat = 0; repeat < 20; ++repeat)
        for (int k = 0; k < zs.cols(); ++k) {
          const TabletopLayout layout = vae.DecodeLayout(zs.col(k));
          if (repeat == 0) parallel[t].push_back(layout);
        }
    });
  for (std::thread& thread : threads) thread.join();
  for (const auto& results : parallel) EXPECT_EQ(results, serial);
}

TEST(LayoutVae, SaveLoadRoundTripIsExact) {
  testing::TempDir dir;
  // A loaded (float32) model saves back to the same bytes …
  const std::string copy = dir.File("copy.bin");
  Trained().Save(copy);
  EXPECT_EQ(ReadBytes(copy), ReadBytes(DefaultLayoutVaePath()));
  // … and a fresh one comes back as its parameters rounded to float32.
  const LayoutVae fresh({8, 11});
  const std::string path = dir.File("fresh.bin");
  fresh.Save(path);
  EXPECT_EQ(ReadBytes(path).size(), 20u + 4u * fresh.num_parameters());
  const LayoutVae loaded = LayoutVae::Load(path);
  EXPECT_EQ(loaded.latent_dim(), 8);
  EXPECT_EQ(loaded.parameters(), fresh.parameters().cast<float>().cast<double>());
  const LayoutVae again = LayoutVae::Load(path);
  const Eigen::VectorXd z = Eigen::VectorXd::LinSpaced(8, -1.0, 1.0);
  EXPECT_EQ(loaded.Decode(z), again.Decode(z));
}

TEST(LayoutVae, LoadNamesThePathAndTheProblem) {
  testing::TempDir dir;
  const std::string good = dir.File("good.bin");
  LayoutVae({4, 1}).Save(good);
  const std::string bytes = ReadBytes(good);

  ExpectInvalid([&] { LayoutVae::Load(dir.File("missing.bin")); }, {"missing.bin", "cannot open"});

  const std::string short_header = dir.File("short_header.bin");
  WriteBytes(short_header, bytes.substr(0, 10));
  ExpectInvalid([&] { LayoutVae::Load(short_header); }, {"short_header.bin", "truncated"});

  const std::string truncated = dir.File("truncated.bin");
  WriteBytes(truncated, bytes.substr(0, bytes.size() - 6));
  ExpectInvalid([&] { LayoutVae::Load(truncated); }, {"truncated.bin", "truncated"});

  const std::string trailing = dir.File("trailing.bin");
  WriteBytes(trailing, bytes + "xy");
  ExpectInvalid([&] { LayoutVae::Load(trailing); }, {"trailing.bin", "trailing"});

  std::string bad = bytes;
  bad[0] = 'X';
  const std::string magic = dir.File("magic.bin");
  WriteBytes(magic, bad);
  ExpectInvalid([&] { LayoutVae::Load(magic); }, {"magic.bin", "magic"});

  bad = bytes;
  bad[8] = 2;
  const std::string version = dir.File("version.bin");
  WriteBytes(version, bad);
  ExpectInvalid([&] { LayoutVae::Load(version); }, {"version.bin", "version 2"});

  bad = bytes;
  bad[12] = 5;  // latent 5 with the parameter count of latent 4
  const std::string count = dir.File("count.bin");
  WriteBytes(count, bad);
  ExpectInvalid([&] { LayoutVae::Load(count); }, {"count.bin", "latent dimension 5"});

  bad = bytes;
  const float nan = std::nanf("");
  std::memcpy(&bad[20 + 4 * 3], &nan, 4);
  const std::string not_finite = dir.File("nan.bin");
  WriteBytes(not_finite, bad);
  ExpectInvalid([&] { LayoutVae::Load(not_finite); }, {"nan.bin", "parameter 3"});

  ExpectInvalid([&] { LayoutVae({4, 1}).Save(dir.File("no/such/dir.bin")); }, {"dir.bin"});
}

TEST(LayoutVae, ChecksItsInputs) {
  const LayoutVae vae({20, 0});
  EXPECT_THROW(vae.Encode(Eigen::VectorXd::Zero(111)), InvalidArgument);
  Eigen::VectorXd occupancy = LayoutOccupancy(RandomLayout(1));
  occupancy[5] = std::nan("");
  EXPECT_THROW(vae.Encode(occupancy), InvalidArgument);
  EXPECT_THROW(vae.Decode(Eigen::VectorXd::Zero(19)), InvalidArgument);
  EXPECT_THROW(vae.DecodeLayout(Eigen::VectorXd::Constant(20, INFINITY)), InvalidArgument);
  EXPECT_THROW(LayoutVae({0, 0}), InvalidArgument);
  Eigen::VectorXd p = vae.parameters();
  p[7] = std::nan("");
  LayoutVae copy = vae;
  EXPECT_THROW(copy.SetParameters(p), InvalidArgument);
  EXPECT_THROW(copy.SetParameters(Eigen::VectorXd::Zero(3)), InvalidArgument);
  EXPECT_THROW(vae.Evaluate(Eigen::MatrixXd::Zero(112, 2), Eigen::MatrixXd::Zero(20, 3), 0.1),
               InvalidArgument);
  EXPECT_THROW(vae.Evaluate(Eigen::MatrixXd::Zero(112, 2), Eigen::MatrixXd::Zero(20, 2), -1.0),
               InvalidArgument);
  LayoutVaeTrainer::Options bad;
  bad.batch_size = 0;
  EXPECT_THROW(LayoutVaeTrainer{bad}, InvalidArgument);
}

TEST(LayoutVaeTrainer, AShortRunLowersTheHeldOutLoss) {
  LayoutVaeTrainer::Options options;
  options.layouts = 3200;
  options.held_out_layouts = 200;
  options.epochs = 2;
  options.batch_size = 32;  // 200 steps
  options.seed = 5;
  LayoutVae vae({20, 5});
  int reports = 0;
  const LayoutVaeTrainer::Summary summary = LayoutVaeTrainer(options).Train(
      &vae, [&](const LayoutVaeTrainer::EpochReport& r) { EXPECT_EQ(r.epoch, ++reports); });
  EXPECT_EQ(reports, 2);
  EXPECT_EQ(summary.steps, 200);
  EXPECT_LT(summary.final.held_out.total, 0.8 * summary.initial_held_out.total)
      << summary.initial_held_out.total << " -> " << summary.final.held_out.total;
}

TEST(LayoutVaeTrainer, IsReproducibleFromItsSeeds) {
  LayoutVaeTrainer::Options options;
  options.layouts = 320;
  options.held_out_layouts = 20;
  options.epochs = 1;
  options.batch_size = 32;
  options.seed = 9;
  LayoutVae a({20, 1}), b({20, 1});
  LayoutVaeTrainer(options).Train(&a);
  LayoutVaeTrainer(options).Train(&b);
  EXPECT_EQ(a.parameters(), b.parameters());
  options.seed = 10;
  LayoutVae c({20, 1});
  LayoutVaeTrainer(options).Train(&c);
  EXPECT_NE(a.parameters(), c.parameters());
}

}  // namespace
}  // namespace cred
