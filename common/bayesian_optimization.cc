#include "common/bayesian_optimization.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <vector>

#include "common/check.h"
#include "common/parallel_for.h"

namespace cred {
namespace {

inline double Sigmoid(double u) { return 1.0 / (1.0 + std::exp(-u)); }

// −UCB over u, where x = sigmoid(u) keeps the point inside the unit cube for
// the unconstrained L-BFGS of Ceres.
class NegativeUpperConfidenceBound : public ceres::FirstOrderFunction {
 public:
  NegativeUpperConfidenceBound(const GaussianProcess* gp, double kappa)
      : gp_(gp), kappa_(kappa) {}

  bool Evaluate(const double* u, double* cost, double* gradient) const override {
    const int d = NumParameters();
    const Eigen::Map<const Eigen::VectorXd> u_vec(u, d);
    const Eigen::VectorXd x = u_vec.unaryExpr(&Sigmoid);
    const GaussianProcess::PointPrediction p = gp_->PredictWithGradient(x);
    *cost = -(p.mean + kappa_ * p.std);
    if (gradient != nullptr) {
      const Eigen::VectorXd dx_du = x.array() * (1.0 - x.array());
      Eigen::Map<Eigen::VectorXd>(gradient, d) =
          -((p.mean_gradient + kappa_ * p.std_gradient).cwiseProduct(dx_du));
    }
    return std::isfinite(*cost);
  }

  int NumParameters() const override { return gp_->num_inputs(); }

 private:
  const GaussianProcess* gp_;
  double kappa_;
};

Eigen::VectorXd Logit(const Eigen::VectorXd& x) {
  // Clamped so a candidate on a face still has a finite u.
  const double eps = 1e-9;
  return x.unaryExpr([eps](double v) {
    const double t = std::clamp(v, eps, 1.0 - eps);
    return std::log(t / (1.0 - t));
  });
}

}  // namespace

BayesianOptimizer::BayesianOptimizer(const Eigen::VectorXd& lower,
                                     const Eigen::VectorXd& upper,
                                     const Options& options)
    : lower_(lower), upper_(upper), options_(options), rng_(options.seed) {
  CRED_CHECK_ARG(lower.size() >= 1, "bounds must have at least one dimension");
  CRED_CHECK_ARG(lower.size() == upper.size(),
                 "lower has " << lower.size() << " entries, upper has "
                              << upper.size());
  CRED_CHECK_ARG(lower.allFinite() && upper.allFinite(),
                 "bounds must be finite");
  CRED_CHECK_ARG((lower.array() < upper.array()).all(),
                 "every lower bound must be below its upper bound; lower = "
                     << lower.transpose() << ", upper = " << upper.transpose());
  CRED_CHECK_ARG((upper - lower).allFinite(),
                 "the box is too wide to represent: upper − lower overflows");
  CRED_CHECK_ARG(std::isfinite(options.kappa) && options.kappa >= 0.0,
                 "kappa must be finite and >= 0, got " << options.kappa);
  CRED_CHECK_ARG(options.init_points >= 0,
                 "init_points must be >= 0, got " << options.init_points);
  CRED_CHECK_ARG(options.n_random_candidates >= 1,
                 "n_random_candidates must be >= 1, got "
                     << options.n_random_candidates);
  CRED_CHECK_ARG(options.n_lbfgs_starts >= 0 &&
                     options.n_lbfgs_starts <= options.n_random_candidates,
                 "n_lbfgs_starts must be in [0, n_random_candidates = "
                     << options.n_random_candidates << "], got "
                     << options.n_lbfgs_starts);
  CRED_CHECK_ARG(options.max_lbfgs_iterations >= 1,
                 "max_lbfgs_iterations must be >= 1, got "
                     << options.max_lbfgs_iterations);
  // Rejects bad surrogate options now rather than at the first guided step.
  static_cast<void>(GaussianProcess(options.gp));
}

Eigen::VectorXd BayesianOptimizer::RandomUnitPoint() {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::VectorXd x(dimension());
  for (int j = 0; j < dimension(); ++j) x[j] = uniform(rng_);
  return x;
}

Eigen::VectorXd BayesianOptimizer::ToTheta(const Eigen::VectorXd& unit) const {
  // Clamped: lower + 1·(upper − lower) may round past upper.
  const Eigen::VectorXd theta =
      lower_ + unit.cwiseProduct(upper_ - lower_);
  return theta.cwiseMax(lower_).cwiseMin(upper_);
}

bool BayesianOptimizer::IsRegistered(const Eigen::VectorXd& theta) const {
  return std::any_of(observations_.begin(), observations_.end(),
                     [&](const Observation& o) { return o.theta == theta; });
}

Eigen::VectorXd BayesianOptimizer::Fallback(const std::string& reason) {
  ++summary_.fallback_suggestions;
  summary_.last_fallback_reason = reason;
  return ToTheta(RandomUnitPoint());
}

Eigen::VectorXd BayesianOptimizer::Suggest() {
  if (num_observations() < options_.init_points || num_observations() == 0) {
    ++summary_.random_suggestions;
    return ToTheta(RandomUnitPoint());
  }
  return GuidedSuggest(nullptr);
}

std::vector<Eigen::VectorXd> BayesianOptimizer::SuggestBatch(int q) {
  return SuggestBatch(q, [](const Eigen::VectorXd&) {});
}

std::vector<Eigen::VectorXd> BayesianOptimizer::SuggestBatch(
    int q, const std::function<void(const Eigen::VectorXd&)>& on_each) {
  CRED_CHECK_ARG(q >= 1, "batch size q = " << q << " must be >= 1");
  std::vector<Eigen::VectorXd> batch;
  // The beliefs go however the batch ends (an evaluation in on_each may
  // throw); the real values are registered later.
  struct DropBeliefs {
    std::vector<Observation>* observations;
    size_t registered;
    ~DropBeliefs() { observations->resize(registered); }
  } drop_beliefs{&observations_, observations_.size()};
  // Fitted at the batch's first guided point; empty before it, and again if a
  // fit or a belief fails (each later point is then fitted anew, as the first).
  std::unique_ptr<Surrogate> surrogate;
  for (int j = 0; j < q; ++j) {
    if (num_observations() < options_.init_points || num_observations() == 0) {
      batch.push_back(Suggest());  // random: needs no belief
      on_each(batch.back());
      continue;
    }
    const bool more = j + 1 < q;
    if (surrogate == nullptr) {
      batch.push_back(GuidedSuggest(more ? &surrogate : nullptr, q - j - 1));  // room for the beliefs to come
    } else {
      batch.push_back(BelievedSuggest(*surrogate));
    }
    on_each(batch.back());
    if (!more) break;
    double believed = std::numeric_limits<double>::quiet_NaN();
    if (surrogate != nullptr) {
      try {
        believed = surrogate->gp.Believe(ToUnit(batch.back()), &surrogate->candidates);
      } catch (const NotPositiveDefiniteError&) {
        surrogate.reset();
      }
    }
    // Without a GP (its fit failed) a fallback's random point has no
    // fitted mean: believe the mean of what is registered.
    if (!std::isfinite(believed)) {
      believed = 0.0;
      for (const Observation& o : observations_) believed += o.value;
      believed /= static_cast<double>(observations_.size());
    }
    if (!IsRegistered(batch.back())) observations_.push_back({batch.back(), believed});
  }
  return batch;
}

Eigen::VectorXd BayesianOptimizer::ToUnit(const Eigen::VectorXd& theta) const {
  return ((theta - lower_).array() / (upper_ - lower_).array()).matrix();
}

Eigen::VectorXd BayesianOptimizer::GuidedSuggest(std::unique_ptr<Surrogate>* keep, int beliefs) {
  const int n = num_observations();
  Eigen::MatrixXd X_unit(n, dimension());
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    X_unit.row(i) = ToUnit(observations_[i].theta).transpose();
    y[i] = observations_[i].value;
  }
  // Candidates drawn ahead are the ones this suggestion would draw only if
  // the generator is where they were drawn from.
  std::optional<Prepared> prepared = std::move(prepared_);
  prepared_.reset();
  if (prepared && !(prepared->from == rng_)) prepared.reset();
  GaussianProcess::Options gp_options = options_.gp;
  gp_options.seed = rng_();
  gp_options.num_threads = options_.num_threads;
  auto surrogate = std::make_unique<Surrogate>(Surrogate{GaussianProcess(gp_options), {}});
  std::optional<std::string> fit_failed;  // why the fit failed
  const auto fit = [&] {
    try {
      summary_.last_fit = surrogate->gp.Fit(X_unit, y);
    } catch (const NotPositiveDefiniteError& e) {
      fit_failed = e.what();
    }
  };
  // The acquisition's random candidates do not depend on the fit: unless
  // prepared, drawn meanwhile on a pool thread, from a copy of the generator
  // that replaces it once the fit has succeeded (a failed fit's fallback
  // draws from where the generator was, as if no candidates had been drawn).
  std::mt19937_64 drawn = rng_;
  Eigen::MatrixXd candidates;
  if (prepared) {
    candidates = std::move(prepared->candidates);
    drawn = prepared->after;
    fit();
  } else {
    ParallelFor(2, ResolveThreads(options_.num_threads), [&](int task) {
      if (task == 0) {
        fit();
      } else {
        candidates = DrawCandidates(&drawn);
      }
    });
  }
  if (fit_failed) return Fallback("GP fit failed: " + *fit_failed);
  rng_ = drawn;
  if (keep != nullptr) {
    surrogate->candidates = surrogate->gp.Track(candidates, beliefs);
  } else {  // nothing to believe later: the predictions alone
    surrogate->candidates.prediction = surrogate->gp.Predict(candidates);
    surrogate->candidates.points = std::move(candidates);
  }
  const Eigen::VectorXd theta = BelievedSuggest(*surrogate);
  if (keep != nullptr) *keep = std::move(surrogate);
  return theta;
}

void BayesianOptimizer::PrepareNextSuggestion() {
  Prepared prepared;
  prepared.from = rng_;
  std::mt19937_64 rng = rng_;
  rng.discard(1);  // the GP's seed, taken from rng_ by the suggestion itself
  prepared.candidates = DrawCandidates(&rng);
  prepared.after = rng;
  prepared_ = std::move(prepared);
}

Eigen::VectorXd BayesianOptimizer::BelievedSuggest(const Surrogate& surrogate) {
  const Eigen::VectorXd theta = ToTheta(MaximizeAcquisition(surrogate));
  if (IsRegistered(theta)) {
    return Fallback("the acquisition maximiser is an already registered θ");
  }
  ++summary_.guided_suggestions;
  return theta;
}

Eigen::MatrixXd BayesianOptimizer::DrawCandidates(std::mt19937_64* rng) const {
  const int d = dimension();
  const int m = options_.n_random_candidates;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::MatrixXd candidates(m, d);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < d; ++j) candidates(i, j) = uniform(*rng);
  }
  return candidates;
}

Eigen::VectorXd BayesianOptimizer::MaximizeAcquisition(const Surrogate& surrogate) {
  const GaussianProcess& gp = surrogate.gp;
  const Eigen::MatrixXd& candidates = surrogate.candidates.points;
  const GaussianProcess::Prediction& p = surrogate.candidates.prediction;
  const int m = static_cast<int>(candidates.rows());
  const Eigen::VectorXd ucb = p.mean + options_.kappa * p.std;

  std::vector<int> order(m);
  std::iota(order.begin(), order.end(), 0);
  const int starts = options_.n_lbfgs_starts;
  std::partial_sort(order.begin(), order.begin() + std::max(starts, 1),
                    order.end(),
                    [&](int a, int b) { return ucb[a] > ucb[b]; });
  Eigen::VectorXd best_x = candidates.row(order[0]).transpose();
  double best_value = ucb[order[0]];

  ceres::GradientProblemSolver::Options solver_options;
  solver_options.line_search_direction_type = ceres::LBFGS;
  // Flat stretches of the acquisition degenerate the cubic step interpolation
  // (and make Ceres log a warning per step); bisection is as accurate here.
  solver_options.line_search_interpolation_type = ceres::BISECTION;
  solver_options.logging_type = ceres::SILENT;
  solver_options.max_num_iterations = options_.max_lbfgs_iterations;
  // The refinements are independent: run on threads, then taken in order of
  // their start, as one thread would.
  std::vector<Eigen::VectorXd> refined(std::max(starts, 0));
  std::vector<double> refined_value(refined.size());
  ParallelFor(starts, ResolveThreads(options_.num_threads), [&](int s) {
    const ceres::GradientProblem problem(new NegativeUpperConfidenceBound(&gp, options_.kappa));
    Eigen::VectorXd u = Logit(candidates.row(order[s]).transpose());
    ceres::GradientProblemSolver::Summary solver_summary;
    ceres::Solve(solver_options, problem, u.data(), &solver_summary);
    refined[s] = u.unaryExpr(&Sigmoid);
    const GaussianProcess::Prediction at_x = gp.Predict(refined[s].transpose());
    refined_value[s] = at_x.mean[0] + options_.kappa * at_x.std[0];
  });
  for (int s = 0; s < starts; ++s) {
    if (std::isfinite(refined_value[s]) && refined_value[s] > best_value) {
      best_value = refined_value[s];
      best_x = refined[s];
    }
  }
  summary_.last_acquisition = best_value;
  return best_x;
}

void BayesianOptimizer::Register(const Eigen::VectorXd& theta, double value) {
  CRED_CHECK_ARG(theta.size() == dimension(),
                 "θ has " << theta.size() << " entries, expected "
                          << dimension());
  CRED_CHECK_ARG(theta.allFinite(), "θ has a non-finite entry");
  CRED_CHECK_ARG(
      (theta.array() >= lower_.array()).all() &&
          (theta.array() <= upper_.array()).all(),
      "θ = " << theta.transpose() << " is outside the bounds [" << lower_.transpose()
             << "] .. [" << upper_.transpose() << "]");
  CRED_CHECK_ARG(std::isfinite(value), "value must be finite, got " << value);
  CRED_CHECK_ARG(!IsRegistered(theta),
                 "θ = " << theta.transpose() << " is already registered");
  observations_.push_back({theta, value});
}

BayesianOptimizer::Observation BayesianOptimizer::Best() const {
  CRED_CHECK_ARG(!observations_.empty(), "no observations registered");
  return *std::max_element(
      observations_.begin(), observations_.end(),
      [](const Observation& a, const Observation& b) { return a.value < b.value; });
}

}  // namespace cred
