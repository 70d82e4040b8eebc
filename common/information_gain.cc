#include "common/information_gain.h"

#include <algorithm>
#include <cmath>

#include "common/check.h"

namespace cred {
namespace {

constexpr double kLn2 = 0.69314718055994530942;

void CheckBeta(double beta) {
  CRED_CHECK_ARG(std::isfinite(beta) && beta > 0.0,
                 "beta must be finite and positive, got " << beta);
}

// Binary entropy in bits of a probability in [0, 1], with 0·log 0 = 0.
double BinaryEntropyBits(double p) {
  double h = 0.0;
  if (p > 0.0) h -= p * std::log(p);
  if (p < 1.0) h -= (1.0 - p) * std::log1p(-p);
  return h / kLn2;
}

// For margins x = β(R_A − R_B) (any shape), writes column sums of
// p = σ(x) and of the entropy h(σ(x)) in nats. With e = e^−|x| and
// q = σ(−|x|) = e/(1+e): h = log(1+e) + |x|·q, one exp and one log1p per entry
// and exact in the tails where p rounds to 0 or 1.
template <typename Derived>
void ColumnSums(const Eigen::ArrayBase<Derived>& x, Eigen::ArrayXd* sum_p,
                Eigen::ArrayXd* sum_h_nats) {
  const Eigen::ArrayXXd abs_x = x.abs();
  const Eigen::ArrayXXd e = (-abs_x).exp();
  const Eigen::ArrayXXd q = e / (1.0 + e);
  *sum_h_nats = (e.log1p() + abs_x * q).colwise().sum().transpose();
  *sum_p = (x >= 0.0).select(1.0 - q, q).colwise().sum().transpose();
}

double MutualInformationBits(double sum_p, double sum_h_nats, double num_samples) {
  const double mi =
      BinaryEntropyBits(sum_p / num_samples) - sum_h_nats / num_samples / kLn2;
  // MI ≥ 0 by concavity of h; rounding can leave a few ulps below zero.
  return std::clamp(mi, 0.0, 1.0);
}

}  // namespace

double InformationGain(const Eigen::VectorXd& reward_a, const Eigen::VectorXd& reward_b,
                       double beta) {
  CheckBeta(beta);
  CRED_CHECK_ARG(reward_a.size() >= 1, "no samples");
  CRED_CHECK_ARG(reward_a.size() == reward_b.size(),
                 "reward_a has " << reward_a.size() << " samples, reward_b "
                                 << reward_b.size());
  CRED_CHECK_ARG(reward_a.allFinite() && reward_b.allFinite(), "rewards are not finite");
  Eigen::ArrayXd sum_p, sum_h;
  ColumnSums(beta * (reward_a - reward_b).array(), &sum_p, &sum_h);
  return MutualInformationBits(sum_p[0], sum_h[0], static_cast<double>(reward_a.size()));
}

Eigen::MatrixXd RewardMatrix(const Eigen::MatrixXd& samples, const Eigen::MatrixXd& features) {
  CRED_CHECK_ARG(samples.rows() >= 1 && samples.cols() >= 1, "samples are empty");
  CRED_CHECK_ARG(features.rows() >= 1, "no trajectories");
  CRED_CHECK_ARG(samples.cols() == features.cols(),
                 "samples have dimension " << samples.cols() << ", features "
                                           << features.cols());
  CRED_CHECK_ARG(samples.allFinite() && features.allFinite(),
                 "samples and features must be finite");
  return samples * features.transpose();
}

Eigen::MatrixXd PairwiseInformationGain(const Eigen::MatrixXd& rewards, double beta) {
  CheckBeta(beta);
  CRED_CHECK_ARG(rewards.rows() >= 1, "no samples");
  CRED_CHECK_ARG(rewards.cols() >= 1, "no trajectories");
  CRED_CHECK_ARG(rewards.allFinite(), "rewards are not finite");
  const Eigen::Index s = rewards.rows();
  const Eigen::Index m = rewards.cols();
  const double num_samples = static_cast<double>(s);
  Eigen::MatrixXd pairwise = Eigen::MatrixXd::Zero(m, m);
  if (m < 2) return pairwise;

  const double spread =
      beta * (rewards.rowwise().maxCoeff() - rewards.rowwise().minCoeff()).maxCoeff();
  constexpr double kMaxLogRange = 600.0;  // e^−600 is far from double underflow
  if (spread > kMaxLogRange) {
    // Rewards so far apart that the factorised form below would underflow:
    // score each pair from its margins (an exp and a log per entry).
    Eigen::ArrayXd sum_p, sum_h;
    for (Eigen::Index a = 0; a + 1 < m; ++a) {
      const Eigen::Index rest = m - a - 1;
      ColumnSums(beta * (rewards.col(a).replicate(1, rest) - rewards.rightCols(rest)).array(),
                 &sum_p, &sum_h);
      for (Eigen::Index k = 0; k < rest; ++k) {
        pairwise(a, a + 1 + k) = pairwise(a + 1 + k, a) =
            MutualInformationBits(sum_p[k], sum_h[k], num_samples);
      }
    }
    return pairwise;
  }

  // Shift each sample's scaled rewards so the largest is 0: y = βR − maxₘ βR ≤ 0
  // and E = eʸ ∈ (0, 1] factorise every pair's odds, e^{β(R_A − R_B)} = E_A/E_B.
  // Per sample and pair, with t = E_A + E_B:
  //   p = E_A / t,   h = ln t − p·y_A − (1 − p)·y_B   (nats),
  // one division per entry instead of an exp and a log; the S·M exps are
  // shared by all pairs. Σₛ ln t is the log of products over runs of `run`
  // samples, short enough that a product neither underflows (t ≥ e^−spread)
  // nor overflows (t ≤ 2). Samples go in blocks so the working set stays in
  // cache (and off the allocator) whatever S is.
  const Eigen::Index run = std::clamp<Eigen::Index>(
      spread > 0.0 ? static_cast<Eigen::Index>(kMaxLogRange / spread) : 64, 1, 64);
  constexpr Eigen::Index kBlock = 256;
  Eigen::MatrixXd sum_p = Eigen::MatrixXd::Zero(m, m);
  Eigen::MatrixXd sum_h = Eigen::MatrixXd::Zero(m, m);  // Σₛ h in nats, upper triangle
  Eigen::ArrayXXd y, e;
  Eigen::ArrayXd t, p;
  for (Eigen::Index begin = 0; begin < s; begin += kBlock) {
    const Eigen::Index len = std::min(kBlock, s - begin);
    y = beta * rewards.middleRows(begin, len).array();
    y.colwise() -= y.rowwise().maxCoeff();
    e = y.exp();
    for (Eigen::Index a = 0; a + 1 < m; ++a) {
      for (Eigen::Index b = a + 1; b < m; ++b) {
        t = e.col(a) + e.col(b);
        p = e.col(a) / t;
        double sum_log_t = 0.0;
        for (Eigen::Index r = 0; r < len; r += run) {
          sum_log_t += std::log(t.segment(r, std::min(run, len - r)).prod());
        }
        // Σ (p·y_A + (1 − p)·y_B) = Σ (y_B + p·(y_A − y_B)).
        sum_h(a, b) += sum_log_t - (y.col(b) + p * (y.col(a) - y.col(b))).sum();
        sum_p(a, b) += p.sum();
      }
    }
  }
  for (Eigen::Index a = 0; a + 1 < m; ++a) {
    for (Eigen::Index b = a + 1; b < m; ++b) {
      pairwise(a, b) = pairwise(b, a) =
          MutualInformationBits(sum_p(a, b), sum_h(a, b), num_samples);
    }
  }
  return pairwise;
}

BestPair MostInformativePair(const Eigen::MatrixXd& pairwise) {
  CRED_CHECK_ARG(pairwise.rows() == pairwise.cols(),
                 "the pairwise matrix is " << pairwise.rows() << "x" << pairwise.cols()
                                           << ", not square");
  CRED_CHECK_ARG(pairwise.rows() >= 2, "need at least two trajectories, got "
                                           << pairwise.rows());
  CRED_CHECK_ARG(pairwise.allFinite(), "the pairwise matrix is not finite");
  BestPair best;
  for (Eigen::Index a = 0; a + 1 < pairwise.rows(); ++a) {
    for (Eigen::Index b = a + 1; b < pairwise.cols(); ++b) {
      // Strictly greater: the first (lowest) pair wins ties.
      if (best.a < 0 || pairwise(a, b) > best.info_gain) {
        best.a = static_cast<int>(a);
        best.b = static_cast<int>(b);
        best.info_gain = pairwise(a, b);
      }
    }
  }
  return best;
}

}  // namespace cred
