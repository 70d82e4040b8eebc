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

// The banded form's bands (PairwiseInformationGain): wide enough that a pair
// two bands apart is decided to within (1 + kBand)·e^−kBand ≈ 1e−20, narrow
// enough that products of kBandRun values of t > e^−kBand stay normal.
constexpr double kBand = 50.0;
constexpr Eigen::Index kBandRun = 12;

// One pair's Σₛ p and Σₛ h (nats) over len samples in the banded form: z ∈
// (−kBand, 0] are the rewards within their band k, E = eᶻ. Both
// trajectories are scored against the top of the upper band; one two or more
// bands lower gets E = 0 (p = 0 or 1, h = 0). `t`, `p` and `y` are len
// scratch values apart from the inputs: a plain loop without reductions, so the
// compiler turns the selects into vector blends (see CMakeLists.txt), then
// Eigen's vectorised sums.
void AddBandedPair(Eigen::Index len, const double* e_a, const double* e_b, const double* z_a,
                   const double* z_b, const int* k_a, const int* k_b, double* __restrict t,
                   double* __restrict p, double* __restrict y, double* sum_p, double* sum_h) {
  const double down = std::exp(-kBand);  // one band lower
  for (Eigen::Index i = 0; i < len; ++i) {
    const int d = k_a[i] - k_b[i];  // > 0: A lies lower
    const double scale_a = d <= 0 ? 1.0 : (d == 1 ? down : 0.0);
    const double scale_b = d >= 0 ? 1.0 : (d == -1 ? down : 0.0);
    const double ea = e_a[i] * scale_a;
    const double eb = e_b[i] * scale_b;
    const double ya = z_a[i] - (d > 0 ? kBand * d : 0.0);
    const double yb = z_b[i] + (d < 0 ? kBand * d : 0.0);
    const double ti = ea + eb;
    const double pi = ea / ti;
    t[i] = ti;
    p[i] = pi;
    y[i] = yb + pi * (ya - yb);  // p·y_A + (1 − p)·y_B
  }
  // Σ ln t as one log of a product kept normal by taking out its binary
  // exponent after every kBandRun factors (each t ∈ (e^−kBand, 2]).
  double mantissa = 1.0;
  long exponent = 0;
  for (Eigen::Index r = 0; r < len; r += kBandRun) {
    int e = 0;
    const Eigen::Index n = std::min(kBandRun, len - r);
    mantissa = std::frexp(mantissa * Eigen::Map<const Eigen::ArrayXd>(t + r, n).prod(), &e);
    exponent += e;
  }
  *sum_p += Eigen::Map<const Eigen::ArrayXd>(p, len).sum();
  *sum_h += std::log(mantissa) + static_cast<double>(exponent) * kLn2 -
            Eigen::Map<const Eigen::ArrayXd>(y, len).sum();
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

  // Shift each sample's scaled rewards so the largest is 0: y = βR − maxₘ βR ≤ 0
  // and E = eʸ ∈ (0, 1] factorise every pair's odds, e^{β(R_A − R_B)} = E_A/E_B.
  // Per sample and pair, with t = E_A + E_B:
  //   p = E_A / t,   h = ln t − p·y_A − (1 − p)·y_B   (nats),
  // one division per entry instead of an exp and a log; the S·M exps are
  // shared by all pairs. Σₛ ln t is the log of products over runs of `run`
  // samples, short enough that a product neither underflows nor overflows
  // (t ≤ 2). Samples go in blocks so the working set stays in cache (and off
  // the allocator) whatever S is.
  //
  // Up to a spread of kMaxLogRange every E is far above underflow. Beyond it,
  // rewards are cut into bands of kBand below each sample's maximum: band
  // k = ⌊−y/kBand⌋ and z = y + k·kBand ∈ (−kBand, 0], E = eᶻ. A pair in the
  // same band or in neighbouring bands is scored against the upper one's top
  // (the lower E times e^−kBand, still ≥ e^−2·kBand); a pair two or more bands
  // apart has |β(R_A − R_B)| > kBand, so p is 0 or 1 and h = 0 to within
  // (1 + kBand)·e^−kBand ≈ 1e−20 — the lower trajectory's E is set to 0, which
  // gives exactly that (AddBandedPair). The S·M exps stay shared by all pairs.
  if (spread > kBand * 1e9) {
    // So far apart that band numbers would overflow an int (no real reward
    // does this): score each pair from its margins, an exp and a log per entry.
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
  const bool banded = spread > kMaxLogRange;
  const Eigen::Index run = std::clamp<Eigen::Index>(
      spread > 0.0 ? static_cast<Eigen::Index>(kMaxLogRange / spread) : 64, 1, 64);
  constexpr Eigen::Index kBlock = 256;
  Eigen::MatrixXd sum_p = Eigen::MatrixXd::Zero(m, m);
  Eigen::MatrixXd sum_h = Eigen::MatrixXd::Zero(m, m);  // Σₛ h in nats, upper triangle
  Eigen::ArrayXXd y, e;
  Eigen::ArrayXXi band;
  Eigen::ArrayXd t, p;
  Eigen::ArrayXd banded_t(kBlock), banded_p(kBlock), banded_y(kBlock);  // AddBandedPair's
  for (Eigen::Index begin = 0; begin < s; begin += kBlock) {
    const Eigen::Index len = std::min(kBlock, s - begin);
    y = beta * rewards.middleRows(begin, len).array();
    y.colwise() -= y.rowwise().maxCoeff();
    if (banded) {
      band = (-y / kBand).floor().cast<int>();
      y += band.cast<double>() * kBand;
    }
    e = y.exp();
    for (Eigen::Index a = 0; a + 1 < m; ++a) {
      for (Eigen::Index b = a + 1; b < m; ++b) {
        if (banded) {
          AddBandedPair(len, e.col(a).data(), e.col(b).data(), y.col(a).data(),
                        y.col(b).data(), band.col(a).data(), band.col(b).data(), banded_t.data(), banded_p.data(), banded_y.data(),
                        &sum_p(a, b), &sum_h(a, b));
          continue;
        }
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
