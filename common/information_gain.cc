#include "common/information_gain.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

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
  const double mi = BinaryEntropyBits(sum_p / num_samples) - sum_h_nats / num_samples / kLn2;
  // MI ≥ 0 by concavity of h; rounding can leave a few ulps below zero.
  return std::clamp(mi, 0.0, 1.0);
}

// Bands of kBand below each sample's maximum (PairwiseInformationGain): e^−kBand
// is 2^−32, so moving a value down whole bands multiplies its E by a power of
// two, which is exact and built from the exponent bits (DropBands); kBand's
// rounding moves a margin by less than 2e−15 a band.
constexpr double kBand = 32.0 * kLn2;
// Trajectories kDecided or more bands apart are more than 3·kBand ≈ 66.5 apart:
// p is 0 or 1 and h = 0 to within (1 + 66.5)·e^−66.5 < 1e−27.
constexpr int kDecided = 4;
// Drops of more than kMaxDrop bands count as kMaxDrop: E > 2^−33·2^−928 stays
// normal (no slow subnormals), and p < 2^−895 where it is smaller still, so
// neither p nor h moves by more than 1e−260.
constexpr double kMaxDrop = 29.0;
// Each t = E_A + E_B lies in (2^−33, 2] (one of the two is in the upper band;
// 2^−33 allows for rounding at band edges), so a product of kRun of them stays
// within (2^−990, 2^30]: normal.
constexpr int kRun = 30;
// Samples a block (PairwiseInformationGain): its working set stays in cache.
constexpr Eigen::Index kBlock = 128;

// Two lanes of doubles and of their bits (GCC/Clang vector extensions: an
// SSE2 register).
using Vec = double __attribute__((vector_size(16)));
using VecBits = uint64_t __attribute__((vector_size(16)));
using VecInt = int32_t __attribute__((vector_size(16)));  // comparisons give −1 or 0
constexpr int kLanes = sizeof(Vec) / sizeof(double);

uint64_t Bits(double x) {
  uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
VecBits Bits(Vec x) { return (VecBits)x; }  // the same bits
double FromBits(uint64_t u) {
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}
Vec FromBits(VecBits u) { return (Vec)u; }

// e·2^−32·n for whole n in [0, kMaxDrop] (doubles or Vecs) and e ≥ 2^−33: adding
// 2^52 puts n in the low mantissa bits, and shifting them into the exponent
// field subtracts 32·n from e's exponent; exact, as the result is normal.
template <typename V>
V DropBands(V e, V n) {
  return FromBits(Bits(e) - (Bits(n + 0x1p52) << 57));
}

template <typename V>
V Min(V x, V y) {
  return y < x ? y : x;
}

// One entry of AddPair (or kLanes of them): t = E_A + E_B, p and
// p·y_A + (1 − p)·y_B, with both scored against the top of their upper band
// (kBanded), or against the sample's maximum when both lie in band 0.
template <bool kBanded, typename V>
void Entry(V e_a, V e_b, V z_a, V z_b, V k_a, V k_b, V* t, V* p, V* y) {
  if constexpr (kBanded) {
    const V top = Min(k_a, k_b);
    const V bottom = top + kMaxDrop;
    const V drop_a = Min(k_a, bottom) - top;
    const V drop_b = Min(k_b, bottom) - top;
    e_a = DropBands(e_a, drop_a);
    e_b = DropBands(e_b, drop_b);
    z_a -= kBand * drop_a;
    z_b -= kBand * drop_b;
  }
  *t = e_a + e_b;
  *p = e_a / *t;
  *y = z_b + *p * (z_a - z_b);
}

template <typename V = Vec, typename T>
V Load(const T* x) {
  V v;
  std::memcpy(&v, x, sizeof v);
  return v;
}

// One pair's Σₛ p and Σₛ h (nats) over len samples from their in-band values
// z ∈ (−kBand, 0], E = eᶻ and band numbers k (PairwiseInformationGain); not
// kBanded when all k are 0. The lower trajectory's E drops by 2^−32 per band
// and its z by kBand. Samples go in groups of kGroup vectors; in a group whose
// pairs are all decided (kDecided, from the band numbers as ints `n`, capped
// so they fit), p is 1 where A lies higher and h is 0. Σ ln t is the log of
// running products, whose binary exponents are taken out after every kRun
// factors.
template <bool kBanded>
void AddPair(Eigen::Index len, const double* e_a, const double* e_b, const double* z_a,
             const double* z_b, const double* k_a, const double* k_b, const int32_t* n_a,
             const int32_t* n_b, double* sum_p, double* sum_h) {
  // Two sets of accumulators, so that two vectors are in flight.
  Vec acc_p[2] = {}, acc_y[2] = {}, prod[2] = {Vec{} + 1.0, Vec{} + 1.0};
  VecBits exponent{};
  auto normalise = [&] {
    for (Vec& x : prod) {
      const VecBits u = Bits(x);
      exponent += (u >> 52) - 1023;  // wraps below zero; read back as signed
      x = FromBits((u & ((uint64_t{1} << 52) - 1)) | Bits(1.0));
    }
  };
  constexpr int kGroup = 2;  // vectors of doubles a group
  constexpr Eigen::Index kGroupLen = kGroup * kLanes;
  constexpr int kIntLanes = sizeof(VecInt) / sizeof(int32_t);
  VecInt decided_p{};  // minus the number of decided entries with p = 1
  int run = 0;         // factors in each product since it was normalised
  auto score = [&](Eigen::Index i) {
    for (int c = 0; c < kGroup; ++c) {
      const Eigen::Index j = i + c * kLanes;
      Vec t, p, y;
      Entry<kBanded>(Load(e_a + j), Load(e_b + j), Load(z_a + j), Load(z_b + j), Load(k_a + j),
                     Load(k_b + j), &t, &p, &y);
      acc_p[c % 2] += p;
      acc_y[c % 2] += y;
      prod[c % 2] *= t;
    }
    if ((run += kGroup / 2) >= kRun) {
      normalise();
      run = 0;
    }
  };
  const Eigen::Index groups = len / kGroupLen;
  if constexpr (kBanded) {
    // Minus the number of entries with A in a higher band, in `upper`; the
    // return value tells whether any pair of the group is near.
    auto compare = [&](Eigen::Index i, VecInt* upper) {
      VecInt near{};
      for (int c = 0; c < kGroupLen / kIntLanes; ++c) {
        const VecInt d =
            Load<VecInt>(n_a + i + c * kIntLanes) - Load<VecInt>(n_b + i + c * kIntLanes);
        near |= (d > -kDecided) & (d < kDecided);
        *upper += d < 0;
      }
      const auto near_bits = (VecBits)near;
      return (near_bits[0] | near_bits[1]) != 0;
    };
    // Count every group as decided and list the near ones without branching
    // (they are few and scattered when rewards spread widely), then score those.
    Eigen::Index near[kBlock / kGroupLen];
    Eigen::Index num_near = 0;
    for (Eigen::Index g = 0; g < groups; ++g) {
      near[num_near] = g * kGroupLen;
      num_near += compare(g * kGroupLen, &decided_p);
    }
    for (Eigen::Index k = 0; k < num_near; ++k) {
      VecInt upper{};
      compare(near[k], &upper);
      decided_p -= upper;
      score(near[k]);
    }
  } else {
    for (Eigen::Index g = 0; g < groups; ++g) score(g * kGroupLen);
  }
  Eigen::Index i = groups * kGroupLen;
  normalise();
  double tail_p = 0.0, tail_y = 0.0, tail_prod = 1.0;  // < kGroup·kLanes factors > 2^−33
  for (; i < len; ++i) {
    double t, p, y;
    Entry<kBanded>(e_a[i], e_b[i], z_a[i], z_b[i], k_a[i], k_b[i], &t, &p, &y);
    tail_p += p;
    tail_y += y;
    tail_prod *= t;
  }
  double exponents = 0.0;
  for (int j = 0; j < kLanes; ++j) {
    tail_prod *= prod[0][j] * prod[1][j];  // each in [1, 2)
    exponents += static_cast<double>(static_cast<int64_t>(exponent[j]));
    tail_p += acc_p[0][j] + acc_p[1][j];
    tail_y += acc_y[0][j] + acc_y[1][j];
  }
  for (int j = 0; j < kIntLanes; ++j) tail_p -= static_cast<double>(decided_p[j]);
  const double log_t = std::log(tail_prod) + exponents * kLn2;
  *sum_p += tail_p;
  *sum_h += log_t - tail_y;
}

}  // namespace

double InformationGain(const Eigen::VectorXd& reward_a, const Eigen::VectorXd& reward_b,
                       double beta) {
  CheckBeta(beta);
  CRED_CHECK_ARG(reward_a.size() >= 1, "no samples");
  CRED_CHECK_ARG(reward_a.size() == reward_b.size(),
                 "reward_a has " << reward_a.size() << " samples, reward_b " << reward_b.size());
  CRED_CHECK_ARG(reward_a.allFinite() && reward_b.allFinite(), "rewards are not finite");
  Eigen::ArrayXd sum_p, sum_h;
  ColumnSums(beta * (reward_a - reward_b).array(), &sum_p, &sum_h);
  return MutualInformationBits(sum_p[0], sum_h[0], static_cast<double>(reward_a.size()));
}

Eigen::MatrixXd RewardMatrix(const Eigen::MatrixXd& samples, const Eigen::MatrixXd& features) {
  CRED_CHECK_ARG(samples.rows() >= 1 && samples.cols() >= 1, "samples are empty");
  CRED_CHECK_ARG(features.rows() >= 1, "no trajectories");
  CRED_CHECK_ARG(samples.cols() == features.cols(),
                 "samples have dimension " << samples.cols() << ", features " << features.cols());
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

  // Shift each sample's scaled rewards so the largest is 0: y = βR − maxₘ βR ≤ 0
  // and E = eʸ ∈ (0, 1] factorise every pair's odds, e^{β(R_A − R_B)} = E_A/E_B.
  // Per sample and pair, with t = E_A + E_B:
  //   p = E_A / t,   h = ln t − p·y_A − (1 − p)·y_B   (nats),
  // one division per entry instead of an exp and a log; the S·M exps are
  // shared by all pairs, and Σₛ ln t is the log of running products.
  //
  // So that no E underflows, rewards are cut into bands of kBand below each
  // sample's maximum: band k = ⌊−y/kBand⌋, z = y + k·kBand ∈ (−kBand, 0] and
  // E = eᶻ. A pair is scored against the top of its upper band, where the
  // lower trajectory has z − j·kBand and E·2^−32j, j bands lower (AddPair):
  // the same p and h, exact but for the drops capped at kMaxDrop (1e−260).
  // Pairs kDecided or more bands apart in a whole group of samples are not
  // scored but counted (p = 0 or 1, h = 0 to 1e−27), so wide spreads, where
  // most pairs are decided, cost no more than ordinary ones; pairs of
  // trajectories that are all in band 0 in a block skip the band arithmetic.
  // Samples go in blocks so the working set stays in cache (and off the
  // allocator) whatever S is.
  if (spread > 5e10) {
    // So far apart that subtracting the maximum (ulps of 1e−5 and more) would
    // blur near-ties: score each pair from its margins, an exp and a log per
    // entry, exact to the precision of the rewards.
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
  Eigen::MatrixXd sum_p = Eigen::MatrixXd::Zero(m, m);
  Eigen::MatrixXd sum_h = Eigen::MatrixXd::Zero(m, m);  // Σₛ h in nats, upper triangle
  Eigen::ArrayXXd z, e, band;
  Eigen::Array<int32_t, Eigen::Dynamic, Eigen::Dynamic> band_int;
  Eigen::ArrayXd deepest;  // each trajectory's lowest band in the block
  for (Eigen::Index begin = 0; begin < s; begin += kBlock) {
    const Eigen::Index len = std::min(kBlock, s - begin);
    z = beta * rewards.middleRows(begin, len).array();
    z.colwise() -= z.rowwise().maxCoeff();
    band = (-z / kBand).floor();
    z += band * kBand;
    e = z.exp();
    deepest = band.colwise().maxCoeff().transpose();
    // Capping keeps each pair's order and never moves two bands apart, so a
    // pair that looks decided is (AddPair).
    band_int = band.min(double{1 << 30}).cast<int32_t>();
    for (Eigen::Index a = 0; a + 1 < m; ++a) {
      for (Eigen::Index b = a + 1; b < m; ++b) {
        const auto add = deepest[a] == 0.0 && deepest[b] == 0.0 ? AddPair<false> : AddPair<true>;
        add(len, e.col(a).data(), e.col(b).data(), z.col(a).data(), z.col(b).data(),
            band.col(a).data(), band.col(b).data(), band_int.col(a).data(), band_int.col(b).data(),
            &sum_p(a, b), &sum_h(a, b));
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
  CRED_CHECK_ARG(pairwise.rows() == pairwise.cols(), "the pairwise matrix is "
                                                         << pairwise.rows() << "x"
                                                         << pairwise.cols() << ", not square");
  CRED_CHECK_ARG(pairwise.rows() >= 2, "need at least two trajectories, got " << pairwise.rows());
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
