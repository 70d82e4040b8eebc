#include "common/gaussian_process.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "common/check.h"

namespace cred {
namespace {

Eigen::MatrixXd RandomMatrix(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) m(i, j) = uniform(rng);
  }
  return m;
}

// A smooth test function with structure on the scale of the unit cube.
Eigen::VectorXd SmoothFunction(const Eigen::MatrixXd& X) {
  Eigen::VectorXd y(X.rows());
  for (int i = 0; i < X.rows(); ++i) {
    y[i] = 3.0 * std::sin(3.0 * X(i, 0)) + X.row(i).squaredNorm() + 1.5;
  }
  return y;
}

void ExpectGradientMatchesFiniteDifferences(const GaussianProcess& gp,
                                            const Eigen::VectorXd& log_scales) {
  Eigen::VectorXd gradient;
  gp.LogMarginalLikelihood(log_scales, &gradient);
  ASSERT_EQ(gradient.size(), log_scales.size());
  const double h = 1e-5;
  for (int j = 0; j < log_scales.size(); ++j) {
    Eigen::VectorXd plus = log_scales, minus = log_scales;
    plus[j] += h;
    minus[j] -= h;
    const double fd = (gp.LogMarginalLikelihood(plus, nullptr) -
                       gp.LogMarginalLikelihood(minus, nullptr)) /
                      (2.0 * h);
    EXPECT_NEAR(gradient[j], fd, 1e-5 * std::max(1.0, std::abs(fd)))
        << "component " << j << " at log scales " << log_scales.transpose();
  }
}

TEST(GaussianProcessTest, PredictionsOnThreadsEqualOneThreadsToTheLastBit) {
  const Eigen::MatrixXd X = RandomMatrix(30, 4, 1);
  const Eigen::MatrixXd Xq = RandomMatrix(5003, 4, 2);  // a short last block
  std::vector<GaussianProcess::Prediction> out;
  for (int threads : {1, 2, 5}) {
    GaussianProcess::Options options;
    options.seed = 3;
    options.num_threads = threads;
    GaussianProcess gp(options);
    gp.Fit(X, SmoothFunction(X));
    out.push_back(gp.Predict(Xq));
  }
  for (size_t t = 1; t < out.size(); ++t) {
    EXPECT_EQ(out[t].mean, out[0].mean) << "run " << t;
    EXPECT_EQ(out[t].std, out[0].std) << "run " << t;
  }
  EXPECT_GT(out[0].std.minCoeff(), 0.0);
}

TEST(GaussianProcessTest, IsotropicLmlGradientMatchesFiniteDifferences) {
  const Eigen::MatrixXd X = RandomMatrix(12, 3, 1);
  GaussianProcess gp;
  gp.Condition(X, SmoothFunction(X), Eigen::VectorXd::Constant(1, 0.5));
  for (double log_scale : {-2.0, -0.7, 0.0, 0.8}) {
    ExpectGradientMatchesFiniteDifferences(gp,
                                           Eigen::VectorXd::Constant(1, log_scale));
  }
}

TEST(GaussianProcessTest, ArdLmlGradientMatchesFiniteDifferences) {
  const Eigen::MatrixXd X = RandomMatrix(12, 3, 2);
  GaussianProcess::Options options;
  options.ard = true;
  GaussianProcess gp(options);
  gp.Condition(X, SmoothFunction(X), Eigen::Vector3d(0.3, 0.6, 1.2));
  ExpectGradientMatchesFiniteDifferences(gp, Eigen::Vector3d(-1.0, -0.3, 0.4));
  ExpectGradientMatchesFiniteDifferences(gp, Eigen::Vector3d(0.2, -1.5, -0.5));
}

TEST(GaussianProcessTest, InterpolatesItsTrainingData) {
  const Eigen::MatrixXd X = RandomMatrix(15, 2, 3);
  const Eigen::VectorXd y = SmoothFunction(X);
  GaussianProcess gp;
  gp.Fit(X, y);
  const GaussianProcess::Prediction p = gp.Predict(X);
  const double y_std = std::sqrt((y.array() - y.mean()).square().mean());
  for (int i = 0; i < X.rows(); ++i) {
    EXPECT_NEAR(p.mean[i], y[i], 1e-3 * y_std) << "point " << i;
    // alpha = 1e-6 leaves a posterior std of at most sqrt(alpha)·std(y).
    EXPECT_LE(p.std[i], 1.01e-3 * y_std) << "point " << i;
  }
  // Away from the data the model is uncertain.
  const GaussianProcess::Prediction far =
      gp.Predict(Eigen::RowVector2d(3.0, -2.0));
  EXPECT_GT(far.std[0], 0.5 * y_std);
}

TEST(GaussianProcessTest, PointPredictionAndGradientsAgreeWithBatch) {
  const Eigen::MatrixXd X = RandomMatrix(10, 3, 4);
  GaussianProcess::Options options;
  options.ard = true;
  GaussianProcess gp(options);
  gp.Fit(X, SmoothFunction(X));
  const Eigen::MatrixXd queries = RandomMatrix(4, 3, 5);
  const GaussianProcess::Prediction batch = gp.Predict(queries);
  const double h = 1e-6;
  for (int q = 0; q < queries.rows(); ++q) {
    const Eigen::VectorXd x = queries.row(q).transpose();
    const GaussianProcess::PointPrediction p = gp.PredictWithGradient(x);
    EXPECT_NEAR(p.mean, batch.mean[q], 1e-10);
    EXPECT_NEAR(p.std, batch.std[q], 1e-8);
    for (int j = 0; j < 3; ++j) {
      Eigen::VectorXd plus = x, minus = x;
      plus[j] += h;
      minus[j] -= h;
      const auto pp = gp.PredictWithGradient(plus);
      const auto pm = gp.PredictWithGradient(minus);
      EXPECT_NEAR(p.mean_gradient[j], (pp.mean - pm.mean) / (2 * h), 1e-5);
      EXPECT_NEAR(p.std_gradient[j], (pp.std - pm.std) / (2 * h), 1e-5);
    }
  }
}

TEST(GaussianProcessTest, FitIsDeterministicForASeed) {
  const Eigen::MatrixXd X = RandomMatrix(9, 2, 6);
  const Eigen::VectorXd y = SmoothFunction(X);
  GaussianProcess::Options options;
  options.ard = true;
  options.seed = 42;
  GaussianProcess a(options), b(options);
  const auto sa = a.Fit(X, y);
  const auto sb = b.Fit(X, y);
  EXPECT_EQ(sa.length_scales, sb.length_scales);
  EXPECT_EQ(sa.log_marginal_likelihood, sb.log_marginal_likelihood);
  EXPECT_EQ(sa.runs, 1 + options.n_restarts);
  EXPECT_GT(sa.iterations, 0);
}

// The kriging believer's update. Without normalisation a belief is exactly a
// conditioning on (x, the mean at x) with the same length scales; with it the
// normalisation is kept, so the mean stays and the variance at x vanishes; and
// the tracked predictions, updated belief by belief, are what Track gives anew.
TEST(GaussianProcessTest, BelievingAPointIsConditioningOnItsMean) {
  const Eigen::MatrixXd X = RandomMatrix(20, 3, 11);
  const Eigen::VectorXd y = SmoothFunction(X);
  const Eigen::MatrixXd Xq = RandomMatrix(700, 3, 12);
  const Eigen::MatrixXd beliefs = RandomMatrix(4, 3, 13);
  for (const bool normalize : {false, true}) {
    SCOPED_TRACE(normalize ? "normalize_y" : "raw y");
    GaussianProcess::Options options;
    options.normalize_y = normalize;
    options.seed = 5;
    GaussianProcess gp(options);
    gp.Fit(X, y);
    const GaussianProcess::Prediction before = gp.Predict(Xq);
    GaussianProcess::TrackedPrediction tracked = gp.Track(Xq);
    EXPECT_EQ(tracked.prediction.mean, before.mean);
    EXPECT_EQ(tracked.prediction.std, before.std);
    // Room made for 2 of the 4 beliefs: the same values to the bit, kept in
    // place and then grown.
    GaussianProcess twin = gp;
    GaussianProcess::TrackedPrediction roomy = twin.Track(Xq, 2);
    EXPECT_EQ(roomy.whitened(), tracked.whitened());
    Eigen::MatrixXd X_all = X;
    Eigen::VectorXd y_all = y;
    for (int b = 0; b < beliefs.rows(); ++b) {
      const Eigen::VectorXd x = beliefs.row(b).transpose();
      const double mean_at_x = gp.Predict(x.transpose()).mean[0];
      EXPECT_NEAR(gp.Believe(x, &tracked), mean_at_x, 1e-12 * std::max(1.0, std::abs(mean_at_x)));
      twin.Believe(x, &roomy);
      EXPECT_EQ(roomy.whitened(), tracked.whitened()) << "belief " << b;
      EXPECT_EQ(roomy.prediction.std, tracked.prediction.std) << "belief " << b;
      EXPECT_EQ(gp.num_observations(), X.rows() + b + 1);
      X_all.conservativeResize(X_all.rows() + 1, Eigen::NoChange);
      X_all.row(X_all.rows() - 1) = x.transpose();
      y_all.conservativeResize(y_all.size() + 1);
      y_all[y_all.size() - 1] = mean_at_x;
      const GaussianProcess::Prediction after = gp.Predict(Xq);
      EXPECT_LT((after.mean - before.mean).cwiseAbs().maxCoeff(), 1e-9) << "belief " << b;
      EXPECT_TRUE((after.std.array() <= before.std.array() + 1e-12).all()) << "belief " << b;
      EXPECT_LT(gp.Predict(x.transpose()).std[0], 1e-2 * before.std.maxCoeff()) << "belief " << b;
      const GaussianProcess::TrackedPrediction fresh = gp.Track(Xq);
      EXPECT_LT((tracked.prediction.mean - fresh.prediction.mean).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LT((tracked.prediction.std - fresh.prediction.std).cwiseAbs().maxCoeff(), 1e-9) << "belief " << b;
      EXPECT_LT((tracked.whitened() - fresh.whitened()).cwiseAbs().maxCoeff(), 1e-9) << "belief " << b;
      if (!normalize) {
        GaussianProcess conditioned(options);
        conditioned.Condition(X_all, y_all, gp.length_scales());
        const GaussianProcess::Prediction reference = conditioned.Predict(Xq);
        EXPECT_LT((after.mean - reference.mean).cwiseAbs().maxCoeff(), 1e-9) << "belief " << b;
        EXPECT_LT((after.std - reference.std).cwiseAbs().maxCoeff(), 1e-9) << "belief " << b;
      }
    }
  }
}

TEST(GaussianProcessTest, BelievingADataPointWithoutJitterIsAClearErrorAndChangesNothing) {
  Eigen::MatrixXd X(3, 1);
  X << 0.1, 0.5, 0.9;
  GaussianProcess::Options options;
  options.alpha = 0.0;
  GaussianProcess gp(options);
  gp.Condition(X, Eigen::Vector3d(1, 2, 3), Eigen::VectorXd::Constant(1, 0.5));
  const Eigen::MatrixXd Xq = RandomMatrix(50, 1, 3);
  GaussianProcess::TrackedPrediction tracked = gp.Track(Xq);
  const GaussianProcess::Prediction before = gp.Predict(Xq);
  EXPECT_THROW(gp.Believe(Eigen::VectorXd::Constant(1, 0.5), &tracked), NotPositiveDefiniteError);
  EXPECT_EQ(gp.num_observations(), 3);
  EXPECT_EQ(gp.Predict(Xq).mean, before.mean);
  EXPECT_EQ(tracked.prediction.std, before.std);
  EXPECT_THROW(gp.Believe(Eigen::VectorXd::Constant(2, 0.5)), InvalidArgument);
  EXPECT_THROW(gp.Believe(Eigen::VectorXd::Constant(1, std::nan(""))), InvalidArgument);
  GaussianProcess::TrackedPrediction stale = gp.Track(Xq);
  gp.Believe(Eigen::VectorXd::Constant(1, 0.3), &stale);
  EXPECT_THROW(gp.Believe(Eigen::VectorXd::Constant(1, 0.7), &tracked), InvalidArgument);  // of 3, not 4, points
}

TEST(GaussianProcessTest, SingularKernelMatrixIsAClearError) {
  Eigen::MatrixXd X(3, 1);
  X << 0.2, 0.2, 0.7;  // a repeated input makes K singular without jitter
  GaussianProcess::Options options;
  options.alpha = 0.0;
  GaussianProcess gp(options);
  EXPECT_THROW(gp.Condition(X, Eigen::Vector3d(1, 2, 3),
                            Eigen::VectorXd::Constant(1, 0.5)),
               NotPositiveDefiniteError);
  EXPECT_FALSE(gp.is_conditioned());
  // The default jitter makes the same data usable.
  GaussianProcess jittered;
  EXPECT_NO_THROW(jittered.Condition(X, Eigen::Vector3d(1, 2, 3),
                                     Eigen::VectorXd::Constant(1, 0.5)));
}

TEST(GaussianProcessTest, BadInputThrowsInvalidArgument) {
  GaussianProcess::Options bad_nu;
  bad_nu.nu = 1.5;
  EXPECT_THROW(GaussianProcess{bad_nu}, InvalidArgument);
  GaussianProcess::Options bad_bounds;
  bad_bounds.length_scale_lower = 2.0;
  bad_bounds.length_scale_upper = 1.0;
  EXPECT_THROW(GaussianProcess{bad_bounds}, InvalidArgument);
  GaussianProcess::Options bad_alpha;
  bad_alpha.alpha = -1.0;
  EXPECT_THROW(GaussianProcess{bad_alpha}, InvalidArgument);

  GaussianProcess gp;
  const Eigen::MatrixXd X = RandomMatrix(5, 2, 7);
  EXPECT_THROW(gp.Predict(X), InvalidArgument);  // not conditioned yet
  EXPECT_THROW(gp.Fit(X, Eigen::VectorXd::Zero(4)), InvalidArgument);
  EXPECT_THROW(gp.Fit(Eigen::MatrixXd(0, 2), Eigen::VectorXd(0)),
               InvalidArgument);
  Eigen::VectorXd y_nan = Eigen::VectorXd::Ones(5);
  y_nan[2] = std::nan("");
  EXPECT_THROW(gp.Fit(X, y_nan), InvalidArgument);
  Eigen::MatrixXd X_inf = X;
  X_inf(1, 1) = INFINITY;
  EXPECT_THROW(gp.Fit(X_inf, Eigen::VectorXd::Ones(5)), InvalidArgument);

  gp.Fit(X, SmoothFunction(X));
  EXPECT_THROW(gp.Predict(Eigen::MatrixXd::Zero(3, 3)), InvalidArgument);
  EXPECT_THROW(gp.PredictWithGradient(Eigen::VectorXd::Zero(1)), InvalidArgument);
  EXPECT_THROW(gp.LogMarginalLikelihood(Eigen::VectorXd::Zero(3), nullptr),
               InvalidArgument);
  EXPECT_THROW(gp.Condition(X, SmoothFunction(X), Eigen::Vector2d(0.5, -1.0)),
               InvalidArgument);
}

// scikit-learn's values for the same model on 8 points of the rescaled Branin
// function (see DESIGN.md §9).
class GaussianProcessReferenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path =
        std::string(CRED_SOURCE_DIR) + "/../shared/reference/gp-matern52-branin.json";
    std::ifstream in(path);
    if (!in) GTEST_SKIP() << "reference file " << path << " is absent";
    ref_ = nlohmann::json::parse(in);
    X_ = Matrix(ref_["X_train"]);
    y_ = Vector(ref_["y_train"]);
    X_test_ = Matrix(ref_["X_test"]);
  }

  static Eigen::MatrixXd Matrix(const nlohmann::json& rows) {
    Eigen::MatrixXd m(rows.size(), rows[0].size());
    for (size_t i = 0; i < rows.size(); ++i) {
      for (size_t j = 0; j < rows[i].size(); ++j) m(i, j) = rows[i][j].get<double>();
    }
    return m;
  }

  static Eigen::VectorXd Vector(const nlohmann::json& values) {
    Eigen::VectorXd v(values.size());
    for (size_t i = 0; i < values.size(); ++i) v[i] = values[i].get<double>();
    return v;
  }

  nlohmann::json ref_;
  Eigen::MatrixXd X_;
  Eigen::VectorXd y_;
  Eigen::MatrixXd X_test_;
};

TEST_F(GaussianProcessReferenceTest, FitMatchesScikitLearn) {
  GaussianProcess gp;
  const GaussianProcess::Summary summary = gp.Fit(X_, y_);
  ASSERT_EQ(summary.length_scales.size(), 1);
  // Agrees with sklearn's optimum to ~1e-8 (the file's fine-grid argmax,
  // 0.281903, is only as precise as its grid).
  EXPECT_NEAR(summary.length_scales[0], ref_["fitted_length_scale"].get<double>(),
              1e-4);
  EXPECT_NEAR(summary.log_marginal_likelihood,
              ref_["log_marginal_likelihood"].get<double>(), 1e-4);
  const GaussianProcess::Prediction p = gp.Predict(X_test_);
  const Eigen::VectorXd mean = Vector(ref_["pred_mean"]);
  const Eigen::VectorXd std = Vector(ref_["pred_std"]);
  for (int i = 0; i < X_test_.rows(); ++i) {
    EXPECT_NEAR(p.mean[i], mean[i], 1e-4) << "test point " << i;
    EXPECT_NEAR(p.std[i], std[i], 1e-4) << "test point " << i;
  }
}

TEST_F(GaussianProcessReferenceTest, PredictionsAtScikitLearnsLengthScaleMatch) {
  GaussianProcess gp;
  gp.Condition(X_, y_,
               Eigen::VectorXd::Constant(1, ref_["fitted_length_scale"].get<double>()));
  const GaussianProcess::Prediction p = gp.Predict(X_test_);
  const Eigen::VectorXd mean = Vector(ref_["pred_mean"]);
  const Eigen::VectorXd std = Vector(ref_["pred_std"]);
  for (int i = 0; i < X_test_.rows(); ++i) {
    EXPECT_NEAR(p.mean[i], mean[i], 1e-8) << "test point " << i;
    EXPECT_NEAR(p.std[i], std[i], 1e-8) << "test point " << i;
  }
}

TEST_F(GaussianProcessReferenceTest, LmlOnTheLengthScaleGridMatches) {
  GaussianProcess gp;
  gp.Condition(X_, y_, Eigen::VectorXd::Constant(1, 1.0));
  const Eigen::VectorXd scales = Vector(ref_["lml_grid"]["length_scale"]);
  const Eigen::VectorXd lml = Vector(ref_["lml_grid"]["lml"]);
  for (int i = 0; i < scales.size(); ++i) {
    const double value =
        gp.LogMarginalLikelihood(Eigen::VectorXd::Constant(1, std::log(scales[i])),
                                 nullptr);
    EXPECT_NEAR(value, lml[i], 1e-6 * std::max(1.0, std::abs(lml[i])))
        << "length scale " << scales[i];
  }
}

TEST_F(GaussianProcessReferenceTest, FixedUnitLengthScaleMatches) {
  GaussianProcess gp;
  gp.Condition(X_, y_, Eigen::VectorXd::Constant(1, 1.0));
  const nlohmann::json& fixed = ref_["fixed_length_scale_1"];
  EXPECT_NEAR(gp.LogMarginalLikelihood(Eigen::VectorXd::Zero(1), nullptr),
              fixed["lml"].get<double>(), 1e-6);
  const GaussianProcess::Prediction p = gp.Predict(X_test_);
  const Eigen::VectorXd mean = Vector(fixed["pred_mean"]);
  const Eigen::VectorXd std = Vector(fixed["pred_std"]);
  for (int i = 0; i < X_test_.rows(); ++i) {
    EXPECT_NEAR(p.mean[i], mean[i], 1e-6) << "test point " << i;
    EXPECT_NEAR(p.std[i], std[i], 1e-6) << "test point " << i;
  }
}

TEST_F(GaussianProcessReferenceTest, RestartsEscapeTheFlatRegionNearTheBound) {
  // From l = 1 the first L-BFGS step overshoots into small l, where K ≈ I and
  // the likelihood is flat at its l → 0 limit: sklearn stops on the bound, we
  // stop inside the same plateau with the same likelihood.
  GaussianProcess::Options options;
  options.n_restarts = 0;
  GaussianProcess single_run(options);
  const GaussianProcess::Summary stuck = single_run.Fit(X_, y_);
  const nlohmann::json& no_restart = ref_["no_restart_fit_from_ls1"];
  EXPECT_EQ(stuck.runs, 1);
  EXPECT_LT(stuck.length_scales[0], 0.05);
  EXPECT_NEAR(stuck.log_marginal_likelihood, no_restart["lml"].get<double>(), 1e-4);

  GaussianProcess with_restarts;
  const GaussianProcess::Summary found = with_restarts.Fit(X_, y_);
  EXPECT_EQ(found.runs, 6);
  EXPECT_GT(found.log_marginal_likelihood, stuck.log_marginal_likelihood + 1.0);
}

}  // namespace
}  // namespace cred
