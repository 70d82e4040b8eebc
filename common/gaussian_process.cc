#include "common/gaussian_process.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "common/check.h"
#include "common/parallel_for.h"

namespace cred {
namespace {

const double kSqrt5 = std::sqrt(5.0);
const double kLog2Pi = std::log(2.0 * M_PI);

// Matérn 5/2 at scaled distance r: (1 + √5 r + 5/3 r²) exp(−√5 r).
inline double Matern52(double r) {
  return (1.0 + kSqrt5 * r + (5.0 / 3.0) * r * r) * std::exp(-kSqrt5 * r);
}

// (5/3)(1 + √5 r) exp(−√5 r): d k / d log(l_j) = this · (Δx_j / l_j)², and
// d k / d x_j = −this · Δx_j / l_j².
inline double Matern52Slope(double r) {
  return (5.0 / 3.0) * (1.0 + kSqrt5 * r) * std::exp(-kSqrt5 * r);
}

// X with column j divided by its length scale (one scale broadcasts).
Eigen::MatrixXd ScaleInputs(const Eigen::Ref<const Eigen::MatrixXd>& X,
                            const Eigen::VectorXd& length_scales) {
  if (length_scales.size() == 1) return X / length_scales[0];
  return X * length_scales.cwiseInverse().asDiagonal();
}

// K(X, X) + alpha·I from already scaled inputs; if slope is not null it
// receives Matern52Slope of every pair (for the likelihood gradient).
void KernelMatrix(const Eigen::MatrixXd& Xs, double alpha, Eigen::MatrixXd* K,
                  Eigen::MatrixXd* slope) {
  const Eigen::Index n = Xs.rows();
  K->resize(n, n);
  if (slope != nullptr) slope->setZero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    (*K)(i, i) = 1.0 + alpha;
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const double r = (Xs.row(i) - Xs.row(j)).norm();
      (*K)(i, j) = (*K)(j, i) = Matern52(r);
      if (slope != nullptr) (*slope)(i, j) = (*slope)(j, i) = Matern52Slope(r);
    }
  }
}

void CheckOptions(const GaussianProcess::Options& o) {
  CRED_CHECK_ARG(o.nu == 2.5,
                 "only the Matérn 5/2 kernel is implemented, got nu = " << o.nu);
  CRED_CHECK_ARG(std::isfinite(o.alpha) && o.alpha >= 0.0,
                 "alpha must be finite and >= 0, got " << o.alpha);
  CRED_CHECK_ARG(o.n_restarts >= 0,
                 "n_restarts must be >= 0, got " << o.n_restarts);
  CRED_CHECK_ARG(std::isfinite(o.length_scale_lower) &&
                     std::isfinite(o.length_scale_upper) &&
                     o.length_scale_lower > 0.0 &&
                     o.length_scale_lower < o.length_scale_upper,
                 "length-scale bounds must satisfy 0 < lower < upper < inf, got ["
                     << o.length_scale_lower << ", " << o.length_scale_upper
                     << "]");
  CRED_CHECK_ARG(o.initial_length_scale >= o.length_scale_lower &&
                     o.initial_length_scale <= o.length_scale_upper,
                 "initial_length_scale " << o.initial_length_scale
                                         << " is outside the bounds ["
                                         << o.length_scale_lower << ", "
                                         << o.length_scale_upper << "]");
  CRED_CHECK_ARG(o.max_iterations >= 1,
                 "max_iterations must be >= 1, got " << o.max_iterations);
}

inline double Sigmoid(double u) { return 1.0 / (1.0 + std::exp(-u)); }

}  // namespace

// −LML over u, where log l = lo + (hi − lo)·sigmoid(u) keeps every length
// scale inside its bounds for the unconstrained L-BFGS of Ceres.
class GaussianProcess::NegativeLogLikelihood : public ceres::FirstOrderFunction {
 public:
  NegativeLogLikelihood(const GaussianProcess* gp, int num_scales)
      : gp_(gp),
        num_scales_(num_scales),
        lo_(std::log(gp->options_.length_scale_lower)),
        hi_(std::log(gp->options_.length_scale_upper)) {}

  bool Evaluate(const double* u, double* cost, double* gradient) const override {
    Eigen::VectorXd log_scales(num_scales_);
    Eigen::VectorXd dlog_du(num_scales_);
    for (int j = 0; j < num_scales_; ++j) {
      const double s = Sigmoid(u[j]);
      log_scales[j] = lo_ + (hi_ - lo_) * s;
      dlog_du[j] = (hi_ - lo_) * s * (1.0 - s);
    }
    double lml = 0.0;
    Eigen::VectorXd grad;
    if (!gp_->TryLogMarginalLikelihood(log_scales, &lml,
                                       gradient != nullptr ? &grad : nullptr)) {
      return false;
    }
    *cost = -lml;
    if (gradient != nullptr) {
      for (int j = 0; j < num_scales_; ++j) gradient[j] = -grad[j] * dlog_du[j];
    }
    return true;
  }

  int NumParameters() const override { return num_scales_; }

  Eigen::VectorXd ToLogScales(const Eigen::VectorXd& u) const {
    return (lo_ + (hi_ - lo_) * u.unaryExpr(&Sigmoid).array()).matrix();
  }

  Eigen::VectorXd FromLogScales(const Eigen::VectorXd& log_scales) const {
    // Clamped away from 0 and 1 so a start on a bound has a finite u.
    const double eps = 1e-12;
    return log_scales.unaryExpr([&](double v) {
      const double t = std::clamp((v - lo_) / (hi_ - lo_), eps, 1.0 - eps);
      return std::log(t / (1.0 - t));
    });
  }

 private:
  const GaussianProcess* gp_;
  int num_scales_;
  double lo_;
  double hi_;
};

GaussianProcess::GaussianProcess(const Options& options) : options_(options) {
  CheckOptions(options_);
}

void GaussianProcess::SetData(const Eigen::MatrixXd& X,
                              const Eigen::VectorXd& y) {
  CRED_CHECK_ARG(X.rows() >= 1 && X.cols() >= 1,
                 "X must be n×d with n, d >= 1, got " << X.rows() << "×"
                                                      << X.cols());
  CRED_CHECK_ARG(X.rows() == y.size(), "X has " << X.rows()
                                                << " rows but y has "
                                                << y.size() << " entries");
  CRED_CHECK_ARG(X.allFinite(), "X has a non-finite entry");
  CRED_CHECK_ARG(y.allFinite(), "y has a non-finite entry");
  conditioned_ = false;
  X_ = X;
  if (options_.normalize_y) {
    y_mean_ = y.mean();
    const double std_dev =
        std::sqrt((y.array() - y_mean_).square().mean());  // population std
    // As sklearn: a (near) constant y is only centred, not scaled.
    y_scale_ = std_dev < 10.0 * std::numeric_limits<double>::epsilon()
                   ? 1.0
                   : std_dev;
  } else {
    y_mean_ = 0.0;
    y_scale_ = 1.0;
  }
  y_normalized_ = (y.array() - y_mean_) / y_scale_;
}

void GaussianProcess::CheckLengthScaleCount(Eigen::Index count) const {
  CRED_CHECK_ARG(X_.rows() > 0,
                 "no data: call Fit or Condition before this");
  CRED_CHECK_ARG(count == 1 || count == X_.cols(),
                 "expected 1 or " << X_.cols() << " length scales, got "
                                  << count);
}

void GaussianProcess::CheckConditioned() const {
  CRED_CHECK_ARG(conditioned_,
                 "the GP is not conditioned: call Fit or Condition first");
}

bool GaussianProcess::TryLogMarginalLikelihood(
    const Eigen::VectorXd& log_length_scales, double* lml,
    Eigen::VectorXd* gradient) const {
  const Eigen::VectorXd scales = log_length_scales.array().exp();
  const Eigen::MatrixXd Xs = ScaleInputs(X_, scales);
  Eigen::MatrixXd K;
  Eigen::MatrixXd slope;
  KernelMatrix(Xs, options_.alpha, &K, gradient != nullptr ? &slope : nullptr);
  const Eigen::LLT<Eigen::MatrixXd> llt(K);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::VectorXd a = llt.solve(y_normalized_);
  const Eigen::Index n = X_.rows();
  const double log_det_half =
      llt.matrixLLT().diagonal().array().log().sum();
  *lml = -0.5 * y_normalized_.dot(a) - log_det_half - 0.5 * n * kLog2Pi;
  if (!std::isfinite(*lml)) return false;
  if (gradient == nullptr) return true;

  // d LML / d θ = ½ tr((a aᵀ − K⁻¹) dK/dθ); the diagonal of dK/dθ is zero.
  const Eigen::MatrixXd K_inv = llt.solve(Eigen::MatrixXd::Identity(n, n));
  const Eigen::MatrixXd W =
      ((a * a.transpose() - K_inv).array() * slope.array()).matrix();
  gradient->setZero(log_length_scales.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      // Both (i, j) and (j, i) contribute: the ½ cancels.
      if (log_length_scales.size() == 1) {
        (*gradient)[0] += W(i, j) * (Xs.row(i) - Xs.row(j)).squaredNorm();
      } else {
        *gradient += W(i, j) *
                     (Xs.row(i) - Xs.row(j)).transpose().array().square().matrix();
      }
    }
  }
  return gradient->allFinite();
}

double GaussianProcess::LogMarginalLikelihood(
    const Eigen::VectorXd& log_length_scales, Eigen::VectorXd* gradient) const {
  CheckLengthScaleCount(log_length_scales.size());
  CRED_CHECK_ARG(log_length_scales.allFinite(),
                 "log length scales must be finite");
  double lml = 0.0;
  if (!TryLogMarginalLikelihood(log_length_scales, &lml, gradient)) {
    throw NotPositiveDefiniteError(
        "GaussianProcess::LogMarginalLikelihood: K(X, X) + alpha·I is not "
        "positive definite at these length scales (alpha = " +
        std::to_string(options_.alpha) + ")");
  }
  return lml;
}

void GaussianProcess::Factorize(const Eigen::VectorXd& length_scales) {
  conditioned_ = false;
  length_scales_ = length_scales;
  X_scaled_ = ScaleInputs(X_, length_scales);
  Eigen::MatrixXd K;
  KernelMatrix(X_scaled_, options_.alpha, &K, nullptr);
  cholesky_.compute(K);
  if (cholesky_.info() != Eigen::Success) {
    throw NotPositiveDefiniteError(
        "GaussianProcess: K(X, X) + alpha·I is not positive definite (alpha = " +
        std::to_string(options_.alpha) +
        "); duplicate inputs need alpha > 0");
  }
  weights_ = cholesky_.solve(y_normalized_);
  conditioned_ = true;
}

void GaussianProcess::Condition(const Eigen::MatrixXd& X,
                                const Eigen::VectorXd& y,
                                const Eigen::VectorXd& length_scales) {
  SetData(X, y);
  CheckLengthScaleCount(length_scales.size());
  CRED_CHECK_ARG(length_scales.allFinite() && (length_scales.array() > 0).all(),
                 "length scales must be finite and > 0");
  Factorize(length_scales);
}

GaussianProcess::Summary GaussianProcess::Fit(const Eigen::MatrixXd& X,
                                              const Eigen::VectorXd& y) {
  SetData(X, y);
  const int num_scales = options_.ard ? static_cast<int>(X.cols()) : 1;
  const double lo = std::log(options_.length_scale_lower);
  const double hi = std::log(options_.length_scale_upper);

  // sklearn's schedule: one run from the initial scale, then n_restarts runs
  // from log-uniform draws within the bounds.
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> uniform(lo, hi);
  std::vector<Eigen::VectorXd> starts;
  starts.push_back(Eigen::VectorXd::Constant(
      num_scales, std::log(options_.initial_length_scale)));
  for (int r = 0; r < options_.n_restarts; ++r) {
    Eigen::VectorXd start(num_scales);
    for (int j = 0; j < num_scales; ++j) start[j] = uniform(rng);
    starts.push_back(start);
  }

  ceres::GradientProblemSolver::Options solver_options;
  solver_options.line_search_direction_type = ceres::LBFGS;
  solver_options.logging_type = ceres::SILENT;
  solver_options.max_num_iterations = options_.max_iterations;
  // On the plateau at small l (K ≈ I) the cubic step interpolation degenerates
  // and Ceres logs a warning per occurrence; bisection converges as well here.
  solver_options.line_search_interpolation_type = ceres::BISECTION;
  // The LML is flat near its optimum: Ceres' default tolerances stop ~1e-5
  // (relative) short in length scale; these match sklearn's optimum to ~1e-8.
  solver_options.function_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-10;

  // The runs are independent: they share the cores (the fit is on the
  // critical path of every guided suggestion), each with its own problem,
  // and are compared below in start order, as one after another would be.
  struct Run {
    bool started = false;  // the kernel matrix at the start is positive definite
    int iterations = 0;
    bool scored = false;
    double lml = 0.0;
    Eigen::VectorXd log_scales;
  };
  std::vector<Run> runs(starts.size());
  const int num_runs = static_cast<int>(starts.size());
  ParallelFor(num_runs, std::min(num_runs, ResolveThreads(options_.num_threads)), [&](int r) {
    // The problem owns its function; keep a view for the change of variables.
    auto* objective = new NegativeLogLikelihood(this, num_scales);
    const ceres::GradientProblem problem(objective);
    Eigen::VectorXd u = objective->FromLogScales(starts[static_cast<size_t>(r)]);
    double start_cost = 0.0;
    Run& run = runs[static_cast<size_t>(r)];
    if (!objective->Evaluate(u.data(), &start_cost, nullptr)) return;
    run.started = true;
    ceres::GradientProblemSolver::Summary solver_summary;
    ceres::Solve(solver_options, problem, u.data(), &solver_summary);
    run.iterations = static_cast<int>(solver_summary.iterations.size());
    // Ceres leaves u at its best point; re-evaluate to guard the record.
    run.log_scales = objective->ToLogScales(u);
    run.scored = TryLogMarginalLikelihood(run.log_scales, &run.lml, nullptr);
  });

  Summary summary;
  double best_lml = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_log_scales;
  for (const Run& run : runs) {
    if (!run.started) {
      ++summary.failed_runs;
      continue;
    }
    ++summary.runs;
    summary.iterations += run.iterations;
    if (run.scored && run.lml > best_lml) {
      best_lml = run.lml;
      best_log_scales = run.log_scales;
    }
  }
  if (summary.runs == 0 || !std::isfinite(best_lml)) {
    throw NotPositiveDefiniteError(
        "GaussianProcess::Fit: K(X, X) + alpha·I is not positive definite at "
        "any optimiser start (alpha = " +
        std::to_string(options_.alpha) + ")");
  }
  Factorize(best_log_scales.array().exp());
  summary.length_scales = length_scales_;
  summary.log_marginal_likelihood = best_lml;
  return summary;
}

void GaussianProcess::PredictBlock(const Eigen::MatrixXd& Xq, Eigen::Index start,
                                   Eigen::Index rows, Eigen::ArrayXXd* r_buffer,
                                   Eigen::MatrixXd* kq_buffer, Prediction* prediction,
                                   Eigen::MatrixXd* whitened) const {
  const Eigen::Index n = X_.rows();
  Eigen::ArrayXXd& r = *r_buffer;
  Eigen::MatrixXd& Kq = *kq_buffer;
  const Eigen::MatrixXd Q = ScaleInputs(Xq.middleRows(start, rows), length_scales_);
  // Differences rather than |a|² + |b|² − 2a·b: exact near the data.
  r.setZero(rows, n);
  for (Eigen::Index j = 0; j < Q.cols(); ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      r.col(i) += (Q.col(j).array() - X_scaled_(i, j)).square();
    }
  }
  r = r.sqrt();
  Kq = ((1.0 + kSqrt5 * r + (5.0 / 3.0) * r.square()) * (-kSqrt5 * r).exp()).matrix();
  prediction->mean.segment(start, rows) =
      ((Kq * weights_).array() * y_scale_ + y_mean_).matrix();
  // Row i of Kq·L⁻ᵀ is (L⁻¹ k_i)ᵀ, so var_i = 1 − its squared norm.
  cholesky_.matrixU().solveInPlace<Eigen::OnTheRight>(Kq);
  prediction->std.segment(start, rows) =
      ((1.0 - Kq.rowwise().squaredNorm().array()).max(0.0).sqrt() * y_scale_).matrix();
  if (whitened != nullptr) whitened->block(start, 0, rows, n) = Kq;
}

GaussianProcess::Prediction GaussianProcess::Predict(
    const Eigen::MatrixXd& Xq) const {
  return PredictInto(Xq, nullptr);
}

GaussianProcess::Prediction GaussianProcess::PredictInto(const Eigen::MatrixXd& Xq,
                                                         Eigen::MatrixXd* whitened) const {
  CheckConditioned();
  CRED_CHECK_ARG(Xq.cols() == X_.cols(), "query points have "
                                             << Xq.cols()
                                             << " columns, the GP has "
                                             << X_.cols() << " inputs");
  CRED_CHECK_ARG(Xq.allFinite(), "query points have a non-finite entry");
  const Eigen::Index m = Xq.rows();
  const Eigen::Index n = X_.rows();
  Prediction prediction;
  prediction.mean.resize(m);
  prediction.std.resize(m);
  // Kept when it has the rows and at least n columns (Track's spare room).
  if (whitened != nullptr && (whitened->rows() != m || whitened->cols() < n)) whitened->resize(m, n);
  // Blocks of queries keep the m×n temporaries small enough to be reused from
  // the heap and stay in cache; fresh multi-megabyte buffers cost more in page
  // faults than the arithmetic. Blocks are split among threads whole, so each
  // is computed exactly as by one thread.
  const Eigen::Index block = std::max<Eigen::Index>(16, 4096 / n);
  const int num_blocks = static_cast<int>((m + block - 1) / block);
  // Below 8 blocks (~1,000 points at n = 30) a thread costs more than it saves.
  const int threads = num_blocks >= 8 ? ResolveThreads(options_.num_threads) : 1;
  std::vector<Eigen::ArrayXXd> r(threads, Eigen::ArrayXXd(block, n));
  std::vector<Eigen::MatrixXd> Kq(threads, Eigen::MatrixXd(block, n));
  ParallelFor(threads, threads, [&](int t) {
    for (int b = t; b < num_blocks; b += threads) {
      const Eigen::Index start = static_cast<Eigen::Index>(b) * block;
      PredictBlock(Xq, start, std::min(block, m - start), &r[t], &Kq[t], &prediction, whitened);
    }
  });
  return prediction;
}

GaussianProcess::PointPrediction GaussianProcess::PredictWithGradient(
    const Eigen::VectorXd& x) const {
  CheckConditioned();
  CRED_CHECK_ARG(x.size() == X_.cols(), "query point has "
                                            << x.size() << " entries, the GP has "
                                            << X_.cols() << " inputs");
  CRED_CHECK_ARG(x.allFinite(), "query point has a non-finite entry");
  const Eigen::Index n = X_.rows();
  const Eigen::Index d = X_.cols();
  const Eigen::VectorXd inv_scales =
      length_scales_.size() == 1
          ? Eigen::VectorXd::Constant(d, 1.0 / length_scales_[0])
          : Eigen::VectorXd(length_scales_.cwiseInverse());
  const Eigen::RowVectorXd xs = x.cwiseProduct(inv_scales).transpose();

  Eigen::VectorXd k(n);
  Eigen::MatrixXd dk(n, d);  // row i: d k(x, x_i) / d x
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::RowVectorXd diff = xs - X_scaled_.row(i);
    const double r = diff.norm();
    k[i] = Matern52(r);
    dk.row(i) = -Matern52Slope(r) * diff.cwiseProduct(inv_scales.transpose());
  }
  const Eigen::VectorXd v = cholesky_.solve(k);
  const double variance = 1.0 - k.dot(v);

  PointPrediction out;
  out.mean = y_mean_ + y_scale_ * k.dot(weights_);
  out.mean_gradient = y_scale_ * (dk.transpose() * weights_);
  if (variance > 0.0) {
    const double std_normalized = std::sqrt(variance);
    out.std = y_scale_ * std_normalized;
    // d σ = d var / (2σ), d var = −2 vᵀ dk.
    out.std_gradient = (-y_scale_ / std_normalized) * (dk.transpose() * v);
  } else {
    out.std = 0.0;
    out.std_gradient = Eigen::VectorXd::Zero(d);
  }
  return out;
}

GaussianProcess::TrackedPrediction GaussianProcess::Track(const Eigen::MatrixXd& Xq, int beliefs) const {
  CRED_CHECK_ARG(beliefs >= 0, "beliefs = " << beliefs << " must be >= 0");
  TrackedPrediction tracked;
  tracked.whitened_storage.resize(Xq.rows(), X_.rows() + beliefs);
  tracked.prediction = PredictInto(Xq, &tracked.whitened_storage);
  tracked.whitened_columns = X_.rows();
  tracked.points = Xq;
  tracked.scaled_points = ScaleInputs(Xq, length_scales_);
  tracked.variance = (1.0 - tracked.whitened().rowwise().squaredNorm().array()).max(0.0).matrix();
  return tracked;
}

double GaussianProcess::Believe(const Eigen::VectorXd& x, TrackedPrediction* tracked) {
  CheckConditioned();
  CRED_CHECK_ARG(x.size() == X_.cols(), "believed point has " << x.size() << " entries, the GP has "
                                                              << X_.cols() << " inputs");
  CRED_CHECK_ARG(x.allFinite(), "believed point has a non-finite entry");
  if (tracked != nullptr) {
    CRED_CHECK_ARG(tracked->whitened_columns == X_.rows() && tracked->points.cols() == X_.cols() &&
                       tracked->whitened_storage.rows() == tracked->points.rows() &&
                       tracked->whitened_storage.cols() >= tracked->whitened_columns &&
                       tracked->scaled_points.rows() == tracked->points.rows() &&
                       tracked->scaled_points.cols() == X_.cols(),
                   "the tracked prediction is not of this GP's data (" << tracked->whitened_columns
                                                                       << " columns, " << X_.rows()
                                                                       << " observations)");
  }
  const Eigen::Index n = X_.rows();
  const Eigen::RowVectorXd xs = ScaleInputs(x.transpose(), length_scales_);
  Eigen::VectorXd k(n);
  for (Eigen::Index i = 0; i < n; ++i) k[i] = Matern52((X_scaled_.row(i) - xs).norm());
  // The new row of the Cholesky factor is [vᵀ, l]: L v = k, l² = k(x, x) + α − |v|².
  const Eigen::VectorXd v = cholesky_.matrixL().solve(k);
  const double l2 = 1.0 + options_.alpha - v.squaredNorm();
  if (!(l2 > 1e-12)) {  // below, rounding decides whether the factor exists
    throw NotPositiveDefiniteError(
        "GaussianProcess::Believe: the point is too close to the data for K + alpha·I to stay "
        "positive definite (alpha = " + std::to_string(options_.alpha) + ")");
  }
  const double believed = k.dot(weights_);  // normalised posterior mean at x
  X_.conservativeResize(n + 1, Eigen::NoChange);
  X_.row(n) = x.transpose();
  y_normalized_.conservativeResize(n + 1);
  y_normalized_[n] = believed;
  try {
    Factorize(length_scales_);
  } catch (const NotPositiveDefiniteError&) {  // rounding, at the edge of l² > 0
    X_.conservativeResize(n, Eigen::NoChange);
    y_normalized_.conservativeResize(n);
    Factorize(length_scales_);
    throw;
  }

  const double believed_original = y_mean_ + y_scale_ * believed;
  if (tracked == nullptr) return believed_original;
  const Eigen::Index m = tracked->points.rows();
  const Eigen::MatrixXd& Q = tracked->scaled_points;  // the length scales are kept
  Eigen::VectorXd w(m);
  for (Eigen::Index i = 0; i < m; ++i) w[i] = Matern52((Q.row(i) - xs).norm());
  // The new whitened column: (k(x_i, x) − row_i · v) / l. The mean is
  // unchanged (the believed value is the mean); the variance loses w².
  w = (w - tracked->whitened() * v) / std::sqrt(l2);
  if (tracked->whitened_storage.cols() <= n) {  // no room left: double it
    tracked->whitened_storage.conservativeResize(Eigen::NoChange, 2 * (n + 1));
  }
  tracked->whitened_storage.col(n) = w;
  tracked->whitened_columns = n + 1;
  tracked->variance = (tracked->variance - w.cwiseAbs2()).cwiseMax(0.0);
  tracked->prediction.std = tracked->variance.cwiseSqrt() * y_scale_;
  return believed_original;
}

}  // namespace cred
