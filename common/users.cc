#include "common/users.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/check.h"
#include "common/seed.h"

namespace cred {
namespace {

// Uniform on [0, 1) from the top 53 bits: the same stream with any standard
// library, unlike std::uniform_real_distribution.
double Uniform(std::mt19937_64& engine) {
  return static_cast<double>(engine() >> 11) * 0x1.0p-53;
}

// Standard normal by Marsaglia's polar method (one value per call; the
// second of the pair is dropped to keep the helper stateless).
double Normal(std::mt19937_64& engine) {
  double u, v, s;
  do {
    u = 2.0 * Uniform(engine) - 1.0;
    v = 2.0 * Uniform(engine) - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  return u * std::sqrt(-2.0 * std::log(s) / s);
}

// Index of the row of centres nearest x (squared Euclidean); ties go low.
int Nearest(const Eigen::MatrixXd& centres, const Eigen::VectorXd& x, double* distance) {
  int best = 0;
  double best_d = (centres.row(0).transpose() - x).squaredNorm();
  for (Eigen::Index c = 1; c < centres.rows(); ++c) {
    const double d = (centres.row(c).transpose() - x).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(c);
    }
  }
  if (distance) *distance = best_d;
  return best;
}

constexpr int kMaxKMeansIterations = 100;

}  // namespace

std::vector<Eigen::VectorXd> GroundTruthUsers(int dim, uint64_t seed, int k, int n) {
  CRED_CHECK_ARG(dim >= 1, "dim must be at least 1, got " << dim);
  CRED_CHECK_ARG(k >= 1, "k must be at least 1, got " << k);
  CRED_CHECK_ARG(n >= k && n <= 10000000, "n must be in [k, 1e7], got n = " << n
                                                                          << ", k = " << k);
  std::mt19937_64 engine(seed);

  // Normalised Gaussian vectors are uniform on the sphere.
  Eigen::MatrixXd points(n, dim);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd x(dim);
    do {
      for (int j = 0; j < dim; ++j) x[j] = Normal(engine);
    } while (x.squaredNorm() == 0.0);
    points.row(i) = x.normalized().transpose();
  }

  // k-means++: the first centre uniformly, each next one with probability
  // proportional to the squared distance to the nearest centre so far.
  Eigen::MatrixXd centres(k, dim);
  centres.row(0) = points.row(std::min<int>(n - 1, static_cast<int>(Uniform(engine) * n)));
  Eigen::VectorXd d2(n);
  for (int i = 0; i < n; ++i) d2[i] = (points.row(i) - centres.row(0)).squaredNorm();
  for (int c = 1; c < k; ++c) {
    const double total = d2.sum();
    CRED_CHECK_ARG(total > 0.0, "the " << n << " points have fewer than k = " << k
                                       << " distinct values in dimension " << dim);
    const double target = Uniform(engine) * total;
    int pick = -1;
    double cumulative = 0.0;
    for (int i = 0; i < n; ++i) {
      if (d2[i] <= 0.0) continue;  // never pick a point that is already a centre
      pick = i;
      cumulative += d2[i];
      if (cumulative > target) break;
    }
    centres.row(c) = points.row(pick);
    for (int i = 0; i < n; ++i)
      d2[i] = std::min(d2[i], (points.row(i) - centres.row(c)).squaredNorm());
  }

  // Lloyd iterations.
  std::vector<int> assignment(n, -1);
  for (int iteration = 0; iteration < kMaxKMeansIterations; ++iteration) {
    bool changed = false;
    Eigen::VectorXd distance(n);
    for (int i = 0; i < n; ++i) {
      const int c = Nearest(centres, points.row(i).transpose(), &distance[i]);
      if (c != assignment[i]) {
        assignment[i] = c;
        changed = true;
      }
    }
    if (!changed) break;
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, dim);
    Eigen::VectorXi counts = Eigen::VectorXi::Zero(k);
    for (int i = 0; i < n; ++i) {
      sums.row(assignment[i]) += points.row(i);
      ++counts[assignment[i]];
    }
    for (int c = 0; c < k; ++c) {
      if (counts[c] > 0) {
        centres.row(c) = sums.row(c) / counts[c];
      } else {
        // Empty cluster: take the point worst served by its centre.
        Eigen::Index worst;
        distance.maxCoeff(&worst);
        centres.row(c) = points.row(worst);
        distance[worst] = 0.0;
      }
    }
  }

  std::vector<Eigen::VectorXd> users;
  users.reserve(k);
  for (int c = 0; c < k; ++c) {
    Eigen::VectorXd centre = centres.row(c).transpose();
    const double norm = centre.norm();
    if (norm > 0.0) {
      users.push_back(centre / norm);
    } else {
      // A cluster of exactly cancelling directions has no mean direction;
      // its first member stands for it.
      int member = 0;
      while (assignment[member] != c) ++member;
      users.push_back(points.row(member).transpose());
    }
  }
  return users;
}

SimulatedUser::SimulatedUser(Options options) : options_(std::move(options)) {
  CRED_CHECK_ARG(options_.w.size() >= 1, "w is empty");
  CRED_CHECK_ARG(options_.w.allFinite(), "w is not finite");
  const double norm = options_.w.norm();
  CRED_CHECK_ARG(norm > 0.0, "w is zero: a user must prefer something");
  CRED_CHECK_ARG(std::isfinite(options_.beta) && options_.beta > 0.0,
                 "beta must be finite and positive, got " << options_.beta);
  options_.w /= norm;
}

Answer SimulatedUser::Choose(int round, const Eigen::VectorXd& phi_a,
                             const Eigen::VectorXd& phi_b) const {
  CRED_CHECK_ARG(phi_a.size() == options_.w.size() && phi_b.size() == options_.w.size(),
                 "features have dimensions " << phi_a.size() << " and " << phi_b.size()
                                             << ", the user's w " << options_.w.size());
  CRED_CHECK_ARG(phi_a.allFinite() && phi_b.allFinite(), "features are not finite");
  const double margin = options_.w.dot(phi_a - phi_b);
  if (options_.rationality == Rationality::kNoiseless) {
    return margin >= 0.0 ? Answer::kA : Answer::kB;
  }
  std::mt19937_64 engine(DeriveSeed(options_.seed, static_cast<uint64_t>(round)));
  return Uniform(engine) < Sigmoid(options_.beta * margin) ? Answer::kA : Answer::kB;
}

Eigen::VectorXd UserStudyNavigationWeights() {
  Eigen::VectorXd w(5);
  w << -1.0, -0.1, -2.0, -5.0, -0.1;
  return w.normalized();
}

Eigen::VectorXd UserStudyTabletopWeights() {
  Eigen::VectorXd w(4);
  w << -0.1, -0.1, -2.0, -1.0;
  return w.normalized();
}

}  // namespace cred
