#pragma once
// Simulated users: the paper's ground-truth weights (K-means centres of random
// unit vectors), a user that answers queries for a known w, and the weights
// of the paper's user study.

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "common/likelihood.h"

namespace cred {

// The paper's ground-truth users: n random unit vectors in dimension dim
// (uniform on the sphere), clustered by K-means into k clusters — k-means++
// seeding, then Lloyd iterations until the assignment is stable or 100
// iterations — and the k centres normalised to unit length. An empty cluster
// is re-seeded with the point farthest from its centre. Deterministic per
// seed. Throws InvalidArgument when dim < 1, k < 1, n < k, n > 10⁷, or the
// points have fewer than k distinct values (e.g. dim = 1 and k > 2).
std::vector<Eigen::VectorXd> GroundTruthUsers(int dim, uint64_t seed, int k = 10,
                                              int n = 1000);

// A user with a known reward weight vector who answers preference queries.
class SimulatedUser {
 public:
  enum class Rationality {
    kNoiseless,  // prefers the trajectory of higher wᵀΦ; ties answer A
    kBoltzmann,  // answers A with probability σ(β·wᵀ(Φ_A − Φ_B))
  };

  struct Options {
    Eigen::VectorXd w;  // normalised to unit length on construction
    Rationality rationality = Rationality::kNoiseless;
    double beta = 1.0;  // used by kBoltzmann
    uint64_t seed = 0;  // used by kBoltzmann
  };

  // Throws InvalidArgument when w is empty, zero or not finite, or beta is not
  // finite and positive.
  explicit SimulatedUser(Options options);

  // The answer to round `round`'s "A or B?" for trajectories with features
  // phi_a and phi_b. A Boltzmann answer is drawn from a stream of its own,
  // seeded from (seed, round): the same question in the same round gets the
  // same answer, so a restarted collector answers as the one before it did.
  // Throws on wrong dimensions or non-finite features.
  Answer Choose(int round, const Eigen::VectorXd& phi_a, const Eigen::VectorXd& phi_b) const;

  // The unit-length weights the user answers with.
  const Eigen::VectorXd& w() const { return options_.w; }
  const Options& options() const { return options_; }

 private:
  Options options_;
};

// The user-study weights of the paper, normalised to unit length.
// Navigation, features [length, paved, grass, asphalt, concrete]:
// ∝ [−1, −0.1, −2, −5, −0.1].
Eigen::VectorXd UserStudyNavigationWeights();
// Tabletop, features [fruit, accessories, electronics waypoints, length]:
// ∝ [−0.1, −0.1, −2, −1].
Eigen::VectorXd UserStudyTabletopWeights();

}  // namespace cred
