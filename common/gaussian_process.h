#pragma once
// Gaussian-process regression with a Matérn-5/2 kernel, the surrogate model of
// CRED's environment design (Bayesian optimisation over θ). Defaults follow
// scikit-learn's GaussianProcessRegressor as configured by the
// BayesianOptimization Python library, which the paper used: unit-amplitude
// Matérn ν = 5/2, alpha = 1e-6 on the diagonal, y normalised by mean and
// population standard deviation, length scale(s) fitted by maximising the log
// marginal likelihood with random restarts.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>

namespace cred {

// The kernel matrix K(X, X) + alpha·I was not numerically positive definite
// (e.g. alpha = 0 with duplicate inputs), so the GP cannot be conditioned.
class NotPositiveDefiniteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class GaussianProcess {
 public:
  struct Options {
    // Matérn smoothness. Only 5/2 is implemented; any other value is rejected.
    double nu = 2.5;
    // Added to the diagonal of K(X, X) (in normalised-y units): jitter that
    // keeps the Cholesky factorisation stable and models tiny noise.
    double alpha = 1e-6;
    // Subtract the mean of y and divide by its population standard deviation
    // before fitting (sklearn's normalize_y); predictions are returned in the
    // original units either way.
    bool normalize_y = true;
    // Optimiser runs besides the one from initial_length_scale, each started
    // from a log-uniform draw within the bounds. The likelihood is often
    // multi-modal: without restarts a fit can end on a bound.
    int n_restarts = 5;
    // Box for every length scale (sklearn's default).
    double length_scale_lower = 1e-5;
    double length_scale_upper = 1e5;
    // Start of the first optimiser run.
    double initial_length_scale = 1.0;
    // One length scale per input dimension instead of one shared.
    bool ard = false;
    // L-BFGS iteration cap per optimiser run.
    int max_iterations = 200;
    // Seeds the restart draws; Fit is deterministic for a given seed.
    std::uint64_t seed = 0;
    // Threads for Fit's optimiser runs and for Predict on many points (0: one
    // per core). The answer does not depend on it: every run and every point
    // is computed as with one thread.
    int num_threads = 0;
  };

  struct Summary {
    // Fitted length scale(s): size 1 (isotropic) or d (ARD).
    Eigen::VectorXd length_scales;
    // Log marginal likelihood of the (normalised) y at the fitted scales.
    double log_marginal_likelihood = 0.0;
    // Optimiser runs that finished (1 + n_restarts unless some failed).
    int runs = 0;
    // Runs abandoned because the kernel matrix at their start was not
    // positive definite.
    int failed_runs = 0;
    // L-BFGS iterations summed over all runs.
    int iterations = 0;
  };

  // Predictive distribution of f at query points, in original y units.
  struct Prediction {
    Eigen::VectorXd mean;
    Eigen::VectorXd std;
  };

  // Prediction at one point with the gradient of mean and std w.r.t. x, for
  // gradient-based maximisation of an acquisition function.
  struct PointPrediction {
    double mean = 0.0;
    double std = 0.0;
    Eigen::VectorXd mean_gradient;
    // Zero where the variance vanishes (sqrt is not differentiable there).
    Eigen::VectorXd std_gradient;
  };

  GaussianProcess() : GaussianProcess(Options()) {}
  explicit GaussianProcess(const Options& options);

  // Conditions on X (n×d, one input per row) and y (n), choosing the length
  // scale(s) that maximise the log marginal likelihood. Throws InvalidArgument
  // on bad input and NotPositiveDefiniteError if no optimiser run could even
  // start (the kernel matrix is singular at every start).
  Summary Fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y);

  // Conditions on X and y with the given length scale(s) and no search:
  // size 1 (isotropic) or d (one per dimension). Throws
  // NotPositiveDefiniteError if the kernel matrix is not positive definite.
  void Condition(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                 const Eigen::VectorXd& length_scales);

  // Log marginal likelihood of the data given at the last Fit/Condition, as a
  // function of log length scale(s) (size 1 or d); if gradient is not null it
  // receives d LML / d log(length scale). Throws NotPositiveDefiniteError if
  // the kernel matrix is not positive definite there.
  double LogMarginalLikelihood(const Eigen::VectorXd& log_length_scales,
                               Eigen::VectorXd* gradient) const;

  // Predictive mean and standard deviation of f (not of a noisy observation:
  // alpha is not added) at each row of Xq (m×d).
  Prediction Predict(const Eigen::MatrixXd& Xq) const;

  // The same at one point, plus gradients w.r.t. x. O(n·d + n²).
  PointPrediction PredictWithGradient(const Eigen::VectorXd& x) const;

  // Predictions at fixed query points that Believe keeps current at O(m·n)
  // per belief instead of Predict's O(m·n·(d + n)).
  struct TrackedPrediction {
    Eigen::MatrixXd points;    // m × d, the query points
    Prediction prediction;     // at them
    Eigen::VectorXd variance;  // of f in normalised-y units
    // m × n: row i is (L⁻¹ k(X, x_i))ᵀ, L the Cholesky factor.
    auto whitened() const { return whitened_storage.leftCols(whitened_columns); }
    // Believe's state: the whitened columns with room for more (a belief
    // adds one; copying the m × n block each time cost more than the
    // arithmetic), and the points with column j divided by l_j.
    Eigen::MatrixXd whitened_storage;
    Eigen::Index whitened_columns = 0;
    Eigen::MatrixXd scaled_points;
  };
  // Predict at the rows of Xq, keeping what Believe needs to update them;
  // `beliefs` is how many Believe calls to make room for (more still work).
  TrackedPrediction Track(const Eigen::MatrixXd& Xq, int beliefs = 0) const;

  // The kriging believer's step (Ginsbourger, Le Riche & Carraro 2010): adds
  // x to the data with the posterior mean at x as its value, keeping the
  // length scales and y's normalisation. The posterior mean is unchanged and
  // the variance shrinks near x; `tracked` (from Track on this GP, or null)
  // is updated to what Track would now give. Returns the believed value (in
  // original y units). Throws NotPositiveDefiniteError if x is too close to
  // the data for the kernel matrix (the GP is then left as it was) and
  // InvalidArgument on a wrong size or a non-finite entry.
  double Believe(const Eigen::VectorXd& x, TrackedPrediction* tracked = nullptr);

  bool is_conditioned() const { return conditioned_; }
  int num_inputs() const { return static_cast<int>(X_.cols()); }
  int num_observations() const { return static_cast<int>(X_.rows()); }
  const Eigen::VectorXd& length_scales() const { return length_scales_; }
  const Options& options() const { return options_; }

 private:
  // The optimiser's objective (−LML in a bounded change of variables).
  class NegativeLogLikelihood;

  void SetData(const Eigen::MatrixXd& X, const Eigen::VectorXd& y);
  void Factorize(const Eigen::VectorXd& length_scales);
  void CheckLengthScaleCount(Eigen::Index count) const;
  void CheckConditioned() const;
  // Predict's work for query rows [start, start + rows), with buffers of the
  // calling thread.
  // With whitened not null, rows [start, start + rows) of it receive Kq·L⁻ᵀ.
  void PredictBlock(const Eigen::MatrixXd& Xq, Eigen::Index start, Eigen::Index rows,
                    Eigen::ArrayXXd* r_buffer, Eigen::MatrixXd* kq_buffer,
                    Prediction* prediction, Eigen::MatrixXd* whitened) const;
  // Predict, and with whitened not null Kq·L⁻ᵀ of all the query points.
  Prediction PredictInto(const Eigen::MatrixXd& Xq, Eigen::MatrixXd* whitened) const;
  // Non-throwing core of LogMarginalLikelihood: false where the kernel matrix
  // is not positive definite.
  bool TryLogMarginalLikelihood(const Eigen::VectorXd& log_length_scales,
                                double* lml, Eigen::VectorXd* gradient) const;

  Options options_;
  Eigen::MatrixXd X_;
  Eigen::VectorXd y_normalized_;
  double y_mean_ = 0.0;
  double y_scale_ = 1.0;

  // State of the conditioned model.
  bool conditioned_ = false;
  Eigen::VectorXd length_scales_;
  Eigen::MatrixXd X_scaled_;              // X_ with column j divided by l_j
  Eigen::LLT<Eigen::MatrixXd> cholesky_;  // of K(X, X) + alpha·I
  Eigen::VectorXd weights_;               // (K + alpha·I)⁻¹ y_normalized_
};

}  // namespace cred
