#pragma once
// The paper's accuracy metric: the Pearson correlation r between the true
// rewards w_trueᵀφ and the estimated rewards ŵᵀφ over a grid of feature
// vectors φ spanning the domain's per-feature ranges. ŵ is the belief mean.

#include <Eigen/Core>
#include <cstdint>

namespace cred {

class Domain;

// Pearson correlation of two samples of equal size ≥ 2; 0 when either is
// constant (the correlation is undefined there, and a constant estimate —
// e.g. ŵ = 0 — carries no information about the ranking). Throws
// InvalidArgument on different sizes, fewer than 2 values or non-finite ones.
double PearsonCorrelation(const Eigen::VectorXd& x, const Eigen::VectorXd& y);

class RewardAccuracy {
 public:
  struct Options {
    // Grid points per feature, spread evenly over [lower, upper] inclusive.
    // 0 chooses the largest n ≤ 5 with nᵈ ≤ max_grid_points (5 for d ≤ 7,
    // 4 for d = 8, 3 for d = 9…10, 2 for d = 11…16; beyond, even 2ᵈ points
    // exceed the default bound and construction throws).
    int points_per_dim = 0;
    // Upper bound on the grid size, for the automatic choice and for an
    // explicit points_per_dim alike (1e5 points of d doubles is a few MB).
    int max_grid_points = 100000;
  };

  // The grid over the box [lower, upper] (per-feature ranges). Throws
  // InvalidArgument when the bounds are empty, of different sizes, not
  // finite or lower > upper somewhere, points_per_dim is 1 or negative, or
  // the grid would exceed max_grid_points.
  RewardAccuracy(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, Options options);
  RewardAccuracy(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);

  // r(w_trueᵀφ, w_estᵀφ) over the grid, in [−1, 1]; invariant to positive
  // scaling of either weight vector. 0 when either reward is constant on the
  // grid (ŵ = 0 in particular). Throws on wrong dimensions or NaN.
  double Evaluate(const Eigen::VectorXd& w_true, const Eigen::VectorXd& w_est) const;

  // The grid, one point per row (the first feature varies fastest).
  const Eigen::MatrixXd& grid() const { return grid_; }
  int dim() const { return static_cast<int>(grid_.cols()); }
  int points_per_dim() const { return points_per_dim_; }

 private:
  int points_per_dim_ = 0;
  Eigen::MatrixXd grid_;
};

// The second accuracy: the Pearson r of w_trueᵀΦ and ŵᵀΦ over the features
// of real trajectories of the domain — a fixed, seeded set of plans and random
// rollouts across environments. On a product grid the paper's r is
// cos(w_true∘range, ŵ∘range) whatever the domain; this one says how well the
// routes, landings or arm motions the domain really produces are ranked, and
// can disagree with the grid's in sign when r is middling.
class TrajectoryAccuracy {
 public:
  struct Options {
    int environments = 6;  // the default θ and environments − 1 uniform random θ
    int plans = 4;         // per environment, plans for uniform random unit w
    int rollouts = 4;      // and random rollouts
    uint64_t seed = 11;
  };

  // Plans and rolls out in `domain` (that is the set-up's cost: a few dozen
  // plans). Throws InvalidArgument on counts < 0, environments < 1, no
  // trajectories at all, or non-finite features.
  TrajectoryAccuracy(const Domain& domain, Options options);
  explicit TrajectoryAccuracy(const Domain& domain);

  // r(w_trueᵀΦ, w_estᵀΦ) over the trajectories, in [−1, 1]; 0 when either is
  // constant on them. Throws on wrong dimensions or NaN.
  double Evaluate(const Eigen::VectorXd& w_true, const Eigen::VectorXd& w_est) const;

  // One row of features per trajectory.
  const Eigen::MatrixXd& features() const { return features_; }

 private:
  Eigen::MatrixXd features_;
};

}  // namespace cred
