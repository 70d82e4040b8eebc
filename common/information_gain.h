#pragma once
// Information gain of a query: the mutual information between the answer and
// w, estimated from S belief samples. With pₛ = P(A ≻ B | wₛ) = σ(β(R_A(wₛ) − R_B(wₛ))),
//   MI = h(meanₛ pₛ) − meanₛ h(pₛ),   h the binary entropy in bits,
// which equals APReL's Σ_answers Σₛ p·log₂(S·p / Σₛ p) / S. It lies in [0, 1] bit.

#include <Eigen/Core>

namespace cred {

// Information gain of one pair from the rewards of A and B under each sample
// (two S-vectors). Throws InvalidArgument when they are empty, of different
// sizes or not finite, or beta is not finite and positive.
double InformationGain(const Eigen::VectorXd& reward_a, const Eigen::VectorXd& reward_b,
                       double beta = 1.0);

// The S×M reward matrix samples·featuresᵀ: entry (s, m) = wₛᵀΦₘ, from S×d
// samples and M×d trajectory features (one row per trajectory).
Eigen::MatrixXd RewardMatrix(const Eigen::MatrixXd& samples, const Eigen::MatrixXd& features);

// The symmetric M×M matrix of the information gain of every pair of the M
// trajectories whose rewards are the columns of rewards (S×M); zero diagonal.
// Throws as InformationGain does, and when M < 1.
Eigen::MatrixXd PairwiseInformationGain(const Eigen::MatrixXd& rewards, double beta = 1.0);

// The most informative pair of a pairwise matrix.
struct BestPair {
  int a = -1;  // a < b
  int b = -1;
  double info_gain = 0.0;
};

// The pair a < b with the largest entry of the upper triangle; ties go to the
// lowest (a, b) in lexicographic order, so the choice is deterministic. Throws
// InvalidArgument unless pairwise is square, at least 2×2 and finite.
BestPair MostInformativePair(const Eigen::MatrixXd& pairwise);

}  // namespace cred
