#include "common/diversity.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.h"

namespace cred {
namespace {

// 1 − cos of two vectors given their norms; 1 if either is zero.
template <typename U, typename V>
double Distance(const Eigen::MatrixBase<U>& u, double norm_u, const Eigen::MatrixBase<V>& v,
                double norm_v) {
  if (norm_u == 0.0 || norm_v == 0.0) return 1.0;
  const double cosine = std::clamp(u.dot(v) / (norm_u * norm_v), -1.0, 1.0);
  return 1.0 - cosine;
}

}  // namespace

double CosineDistance(const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
  CRED_CHECK_ARG(u.size() >= 1, "vectors are empty");
  CRED_CHECK_ARG(u.size() == v.size(), "sizes differ: " << u.size() << " and " << v.size());
  CRED_CHECK_ARG(u.allFinite() && v.allFinite(), "vectors are not finite");
  return Distance(u, u.norm(), v, v.norm());
}

std::vector<int> SelectDiverseWeights(const Eigen::MatrixXd& samples, int count,
                                      const Eigen::VectorXd& belief_mean) {
  CRED_CHECK_ARG(samples.rows() >= 1 && samples.cols() >= 1,
                 "samples are empty (" << samples.rows() << "x" << samples.cols() << ")");
  CRED_CHECK_ARG(samples.allFinite(), "samples are not finite");
  CRED_CHECK_ARG(count >= 1, "count must be at least 1, got " << count);
  CRED_CHECK_ARG(belief_mean.size() == samples.cols(),
                 "the mean has dimension " << belief_mean.size() << ", samples "
                                           << samples.cols());
  CRED_CHECK_ARG(belief_mean.allFinite(), "the mean is not finite");

  const Eigen::Index n = samples.rows();
  const int kept = static_cast<int>(std::min<Eigen::Index>(count, n));
  const Eigen::VectorXd norms = samples.rowwise().norm();
  const double mean_norm = belief_mean.norm();

  std::vector<int> chosen;
  chosen.reserve(kept);
  std::vector<bool> taken(n, false);
  // nearest[i]: distance from sample i to the closest chosen sample.
  Eigen::VectorXd nearest(n);

  int first = 0;
  double best = Distance(samples.row(0).transpose(), norms[0], belief_mean, mean_norm);
  for (Eigen::Index i = 1; i < n; ++i) {
    const double d = Distance(samples.row(i).transpose(), norms[i], belief_mean, mean_norm);
    if (d < best) {
      best = d;
      first = static_cast<int>(i);
    }
  }
  int next = first;
  nearest.setConstant(std::numeric_limits<double>::infinity());
  while (static_cast<int>(chosen.size()) < kept) {
    chosen.push_back(next);
    taken[next] = true;
    int farthest = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (taken[i]) continue;
      nearest[i] = std::min(nearest[i], Distance(samples.row(i).transpose(), norms[i],
                                                 samples.row(next).transpose(), norms[next]));
      if (farthest < 0 || nearest[i] > nearest[farthest]) farthest = static_cast<int>(i);
    }
    next = farthest;
  }
  return chosen;
}

std::vector<int> SelectDiverseWeights(const Eigen::MatrixXd& samples, int count) {
  CRED_CHECK_ARG(samples.rows() >= 1 && samples.cols() >= 1,
                 "samples are empty (" << samples.rows() << "x" << samples.cols() << ")");
  return SelectDiverseWeights(samples, count, samples.colwise().mean().transpose());
}

}  // namespace cred
