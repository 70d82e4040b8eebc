#pragma once
// Bayesian optimisation of a black-box function over a box, CRED's environment
// design: θ is an environment parameter vector, the value its information gain.
// Defaults follow the BayesianOptimization Python library used by the paper: a
// Matérn-5/2 GP surrogate (see gaussian_process.h), UCB acquisition μ + κσ with
// κ = 2.576, 5 random initial points, the acquisition maximised by 10,000
// random candidates refined by 10 L-BFGS runs. Unlike the library, θ is scaled
// to the unit cube before the GP, so one length scale suits every dimension.
//
// The interface is ask/tell and maximises:
//   BayesianOptimizer bo(lower, upper);
//   for (...) { θ = bo.Suggest(); bo.Register(θ, f(θ)); }
//   bo.Best();
//
// Parallel evaluation: while fewer than init_points observations are
// registered, each Suggest returns the next seeded random point without
// looking at the data, so up to init_points suggestions (or more: it keeps
// drawing random points) can be evaluated at once and registered in any
// order. Once init_points observations are in, Suggest is guided by the GP
// and depends only on the registered data, so guided suggestions are meant to
// be evaluated one at a time; SuggestBatch proposes q guided points to be
// evaluated together (the kriging believer).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "common/gaussian_process.h"

namespace cred {

class BayesianOptimizer {
 public:
  struct Options {
    // Exploration weight of the upper confidence bound μ + κσ.
    double kappa = 2.576;
    // Random suggestions before the GP guides (the library's init_points).
    int init_points = 5;
    // Uniform random candidates scored by the acquisition each guided step.
    int n_random_candidates = 10000;
    // L-BFGS refinements, started from the best candidates.
    int n_lbfgs_starts = 10;
    // L-BFGS iteration cap per refinement.
    int max_lbfgs_iterations = 50;
    // Seeds the random points, candidates and GP restarts: a run is
    // deterministic given the seed and the registered values.
    std::uint64_t seed = 0;
    // Threads for the acquisition's candidates and L-BFGS refinements, and
    // the GP's predictions (0: one per core; overrides gp.num_threads).
    // Suggestions do not depend on it.
    int num_threads = 0;
    // The surrogate; its seed is ignored (each fit draws one from `seed`).
    GaussianProcess::Options gp;
  };

  struct Observation {
    Eigen::VectorXd theta;
    double value = 0.0;
  };

  struct Summary {
    // Suggestions that were random by design (the initial design).
    int random_suggestions = 0;
    // Suggestions that maximised the acquisition.
    int guided_suggestions = 0;
    // Guided steps that fell back to a random point: the GP fit failed
    // numerically or the maximiser landed on an already registered θ.
    int fallback_suggestions = 0;
    std::string last_fallback_reason;
    // Of the most recent successful GP fit.
    GaussianProcess::Summary last_fit;
    // Acquisition value (in the original units) of the last guided suggestion.
    double last_acquisition = 0.0;
  };

  // lower and upper bound θ (same size d >= 1, lower < upper, finite).
  BayesianOptimizer(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper)
      : BayesianOptimizer(lower, upper, Options()) {}
  BayesianOptimizer(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                    const Options& options);

  // The next θ to evaluate, inside the bounds. See the file comment for which
  // suggestions are random and which are guided.
  Eigen::VectorXd Suggest();

  // q points to evaluate together. Random while fewer than init_points are
  // registered; then the kriging believer (Ginsbourger, Le Riche & Carraro,
  // "Kriging is well-suited to parallelize optimization", 2010): each point
  // maximises the acquisition of a GP that believes the points before it
  // return their posterior mean, so the batch spreads out where one step
  // would have suggested the same point q times. As in that paper the GP is
  // fitted once per batch: the later points keep its length scales, its
  // normalisation of y and its random candidates, and each belief updates
  // the candidates' variance in O(candidates × n) (GaussianProcess::Believe)
  // instead of a new fit and prediction. The beliefs are dropped before it
  // returns; register the real values. SuggestBatch(1) is Suggest().
  std::vector<Eigen::VectorXd> SuggestBatch(int q);
  // The same, calling on_each with each point as soon as it is chosen (before
  // the next is computed), so its evaluation can start meanwhile.
  std::vector<Eigen::VectorXd> SuggestBatch(
      int q, const std::function<void(const Eigen::VectorXd&)>& on_each);

  // Draws now the random acquisition candidates of the next guided
  // suggestion, for a caller that waits anyway (for a batch's evaluations):
  // that suggestion then skips the draw. They come from the generator's
  // state, which is checked when the suggestion comes, so the suggestions
  // are the same with or without it (a fallback's random point in between
  // makes the next suggestion draw its own).
  void PrepareNextSuggestion();

  // Records f(θ) = value. Throws InvalidArgument if θ has the wrong size, is
  // outside the bounds or not finite, if value is not finite, or if θ was
  // registered before.
  void Register(const Eigen::VectorXd& theta, double value);

  // The observation with the highest value; throws InvalidArgument if none.
  Observation Best() const;

  int num_observations() const { return static_cast<int>(observations_.size()); }
  int dimension() const { return static_cast<int>(lower_.size()); }
  const std::vector<Observation>& observations() const { return observations_; }
  const Summary& summary() const { return summary_; }
  const Options& options() const { return options_; }

 private:
  Eigen::VectorXd RandomUnitPoint();
  Eigen::VectorXd ToTheta(const Eigen::VectorXd& unit) const;
  bool IsRegistered(const Eigen::VectorXd& theta) const;
  // n_random_candidates uniform points of the unit cube, drawn from *rng.
  Eigen::MatrixXd DrawCandidates(std::mt19937_64* rng) const;
  // The GP of a batch's first guided point and its candidates' predictions,
  // which the batch's beliefs then update.
  struct Surrogate {
    GaussianProcess gp;
    GaussianProcess::TrackedPrediction candidates;
  };
  // The maximiser over the unit cube: the best candidate refined by L-BFGS.
  Eigen::VectorXd MaximizeAcquisition(const Surrogate& surrogate);
  Eigen::VectorXd Fallback(const std::string& reason);
  // A guided suggestion from a new fit. With `keep` not null and the fit
  // successful, *keep receives the surrogate (else it is left empty), with
  // room for `beliefs` beliefs at its candidates.
  Eigen::VectorXd GuidedSuggest(std::unique_ptr<Surrogate>* keep, int beliefs = 0);
  // A guided suggestion from a batch's believing surrogate.
  Eigen::VectorXd BelievedSuggest(const Surrogate& surrogate);
  Eigen::VectorXd ToUnit(const Eigen::VectorXd& theta) const;

  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  Options options_;
  std::mt19937_64 rng_;
  // A guided suggestion's candidates, drawn ahead by PrepareNextSuggestion
  // from the generator state `from` (after the GP seed the suggestion takes
  // from it first), and the generator's state after them.
  struct Prepared {
    std::mt19937_64 from;
    Eigen::MatrixXd candidates;
    std::mt19937_64 after;
  };
  std::optional<Prepared> prepared_;
  std::vector<Observation> observations_;
  Summary summary_;
};

}  // namespace cred
