#include "common/accuracy.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "common/check.h"
#include "common/domain.h"
#include "common/seed.h"

namespace cred {
namespace {

// nᵈ, or max + 1 as soon as it exceeds max (no overflow).
int64_t GridSize(int n, int64_t d, int64_t max) {
  int64_t size = 1;
  for (int64_t i = 0; i < d; ++i) {
    size *= n;
    if (size > max) return max + 1;
  }
  return size;
}

}  // namespace

double PearsonCorrelation(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  CRED_CHECK_ARG(x.size() == y.size(), "sizes differ: " << x.size() << " and " << y.size());
  CRED_CHECK_ARG(x.size() >= 2, "need at least 2 values, got " << x.size());
  CRED_CHECK_ARG(x.allFinite() && y.allFinite(), "values are not finite");
  const Eigen::ArrayXd dx = x.array() - x.mean();
  const Eigen::ArrayXd dy = y.array() - y.mean();
  const double sxx = dx.square().sum();
  const double syy = dy.square().sum();
  if (!(sxx > 0.0) || !(syy > 0.0)) return 0.0;
  const double r = (dx * dy).sum() / std::sqrt(sxx * syy);
  return std::max(-1.0, std::min(1.0, r));
}

RewardAccuracy::RewardAccuracy(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                               Options options) {
  CRED_CHECK_ARG(lower.size() >= 1, "the feature ranges are empty");
  CRED_CHECK_ARG(lower.size() == upper.size(),
                 "lower has " << lower.size() << " features, upper " << upper.size());
  CRED_CHECK_ARG(lower.allFinite() && upper.allFinite(), "the feature ranges are not finite");
  CRED_CHECK_ARG((lower.array() <= upper.array()).all(),
                 "lower exceeds upper for some feature: lower " << lower.transpose()
                                                               << ", upper "
                                                               << upper.transpose());
  CRED_CHECK_ARG(options.max_grid_points >= 2,
                 "max_grid_points must be at least 2, got " << options.max_grid_points);
  const int64_t d = lower.size();
  const int64_t max = options.max_grid_points;
  int n = options.points_per_dim;
  if (n == 0) {
    for (n = 5; n > 2 && GridSize(n, d, max) > max; --n) {
    }
  }
  CRED_CHECK_ARG(n >= 2, "points_per_dim must be 0 (automatic) or at least 2, got " << n);
  CRED_CHECK_ARG(GridSize(n, d, max) <= max,
                 n << " points in each of " << d << " dimensions exceed max_grid_points = "
                   << max);
  points_per_dim_ = n;

  const int64_t size = GridSize(n, d, max);
  grid_.resize(size, d);
  // Point i has digit (i / nʲ) mod n in base n for feature j.
  for (int64_t i = 0; i < size; ++i) {
    int64_t rest = i;
    for (int64_t j = 0; j < d; ++j) {
      const int64_t digit = rest % n;
      rest /= n;
      const double fraction = static_cast<double>(digit) / static_cast<double>(n - 1);
      grid_(i, j) = lower[j] + fraction * (upper[j] - lower[j]);
    }
  }
}

RewardAccuracy::RewardAccuracy(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper)
    : RewardAccuracy(lower, upper, Options()) {}

double RewardAccuracy::Evaluate(const Eigen::VectorXd& w_true,
                                const Eigen::VectorXd& w_est) const {
  CRED_CHECK_ARG(w_true.size() == dim() && w_est.size() == dim(),
                 "weights have dimensions " << w_true.size() << " and " << w_est.size()
                                            << ", the grid " << dim());
  CRED_CHECK_ARG(w_true.allFinite() && w_est.allFinite(), "weights are not finite");
  return PearsonCorrelation(grid_ * w_true, grid_ * w_est);
}

TrajectoryAccuracy::TrajectoryAccuracy(const Domain& domain, Options options) {
  CRED_CHECK_ARG(options.environments >= 1,
                 "environments must be >= 1, got " << options.environments);
  CRED_CHECK_ARG(options.plans >= 0 && options.rollouts >= 0,
                 "plans and rollouts must be >= 0, got " << options.plans << " and "
                                                         << options.rollouts);
  CRED_CHECK_ARG(options.plans + options.rollouts >= 1, "no trajectories to score");
  const ParameterSpace& space = domain.parameter_space();
  const int d = domain.feature_dim();
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal;
  std::vector<Eigen::VectorXd> rows;
  for (int e = 0; e < options.environments; ++e) {
    Eigen::VectorXd theta = domain.default_theta();
    if (e > 0) {
      for (int i = 0; i < space.dim(); ++i) {
        const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
        theta[i] = space.lower[i] + u * (space.upper[i] - space.lower[i]);
      }
    }
    const auto env = domain.MakeEnvironment(theta);
    for (int k = 0; k < options.plans; ++k) {
      Eigen::VectorXd w = Eigen::VectorXd::NullaryExpr(d, [&] { return normal(rng); });
      rows.push_back(domain.Plan(*env, w / w.norm()).features);
    }
    for (const Trajectory& t :
         domain.RandomRollouts(*env, options.rollouts, DeriveSeed(options.seed, e))) {
      rows.push_back(t.features);
    }
  }
  features_.resize(static_cast<Eigen::Index>(rows.size()), d);
  for (size_t i = 0; i < rows.size(); ++i) {
    CRED_CHECK_ARG(rows[i].size() == d && rows[i].allFinite(),
                   "trajectory " << i << " of domain '" << domain.name()
                                 << "' has no finite features of dimension " << d);
    features_.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  }
}

TrajectoryAccuracy::TrajectoryAccuracy(const Domain& domain)
    : TrajectoryAccuracy(domain, Options()) {}

double TrajectoryAccuracy::Evaluate(const Eigen::VectorXd& w_true,
                                    const Eigen::VectorXd& w_est) const {
  const Eigen::Index d = features_.cols();
  CRED_CHECK_ARG(w_true.size() == d && w_est.size() == d,
                 "weights have dimensions " << w_true.size() << " and " << w_est.size()
                                            << ", the trajectories' features " << d);
  CRED_CHECK_ARG(w_true.allFinite() && w_est.allFinite(), "weights are not finite");
  return PearsonCorrelation(features_ * w_true, features_ * w_est);
}

}  // namespace cred
