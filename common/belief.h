#pragma once
// The belief over reward weights: p(w | answers) ∝ Πₖ σ(β·Iₖ·wᵀ(Φ_Aₖ − Φ_Bₖ)) under a
// uniform prior on the unit ball ‖w‖₂ ≤ 1, represented by samples from an
// adaptive Metropolis chain (Haario, Saksman & Tamminen 2001).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/likelihood.h"

namespace cred {

// Samples of the belief and the chain's diagnostics.
struct Belief {
  Eigen::MatrixXd samples;  // S×d, one weight vector per row, in chain order
  Eigen::VectorXd mean;     // mean of the rows of samples
  // Accepted proposals / proposals after burn-in. Proposals outside the unit
  // ball count as rejected.
  double acceptance_rate = 0.0;
  // See EffectiveSampleSize below.
  double effective_sample_size = 0.0;
  int num_answers = 0;  // number of preferences the belief conditions on

  int dim() const { return static_cast<int>(samples.cols()); }
  int num_samples() const { return static_cast<int>(samples.rows()); }
};

// Effective sample size of a chain (S×d, rows in chain order): the mean over
// the d coordinates of S/τ with the integrated autocorrelation time
// τ = −1 + 2·Σₘ (ρ₂ₘ + ρ₂ₘ₊₁), where ρₖ is the lag-k autocorrelation (biased
// estimator, divided by S) and the sum stops at the first pair whose sum is
// not positive (Geyer's initial positive sequence, 1992). A coordinate that
// never changes has ESS 1. Each coordinate's ESS is capped at S·max(1, log₁₀ S),
// as Stan does, so anticorrelated chains cannot report absurd values.
// Throws InvalidArgument on an empty or non-finite chain.
double EffectiveSampleSize(const Eigen::MatrixXd& chain);

namespace internal {
// The adaptive proposal's arithmetic for d ≤ kSmallDim, in the order of
// operations of Eigen's (its unblocked LLT, and its triangular matrix-vector
// product, one panel wide up to 8), so a chain is the same to the bit as
// with Eigen, without the dynamic-size overhead (a sixth of a Sample at
// d = 5). BeliefSampler uses Eigen's own beyond kSmallDim.
constexpr int kSmallDim = 8;
// The Cholesky factor of the d×d column-major `a` (its lower triangle read)
// into the lower triangle of `l`, as Eigen::LLT computes it; false, with `l`
// unchanged, where that fails (a pivot <= 0). `work` holds d² doubles.
bool SmallCholesky(int d, const double* a, double* work, double* l);
// y = x + L·z for the lower triangle of the d×d column-major `l`.
void SmallProposal(int d, const double* x, const double* l, const double* z, double* y);
}  // namespace internal

class BeliefSampler {
 public:
  struct Options {
    // Samples kept (rows of Belief::samples).
    int num_samples = 1000;
    // Iterations discarded before the first kept sample. The chain starts at
    // the centre of the ball (inside it, positive density for any answers).
    int burn_in = 1000;
    // Keep every thin-th iteration after burn-in; the chain runs
    // burn_in + num_samples·thin iterations. 10 keeps the lag-1 correlation of
    // kept samples low at d ≈ 5 while one Sample stays in milliseconds.
    int thin = 10;
    // Rationality β of the Boltzmann likelihood.
    double beta = 1.0;
    uint64_t seed = 0;
    // Standard deviation σ₀ of the initial isotropic proposal C₀ = σ₀²·I,
    // used for iterations t ≤ adaptation_start. 0.1 is small against the
    // unit ball so early proposals are mostly accepted while the chain
    // gathers the states the adapted covariance is estimated from.
    double initial_proposal_scale = 0.1;
    // t₀: from iteration t₀ + 1 on, the proposal is N(x, s_d·Cov(x₀…x_{t−1}) +
    // s_d·ε·I) with s_d = 2.4²/d. 200 states give a usable d×d covariance for
    // the dimensions of the CRED domains (d ≤ 6).
    int adaptation_start = 200;
    // ε > 0 keeps the adapted covariance positive definite.
    double epsilon = 1e-6;
  };

  // Throws InvalidArgument on options out of range (counts < 1 or negative,
  // non-finite or non-positive beta, scale or epsilon).
  explicit BeliefSampler(Options options);
  BeliefSampler();  // default Options

  // Samples p(w | preferences) in dimension dim. Deterministic for a given
  // seed (own normal/uniform draws from std::mt19937_64, independent of the
  // standard library's distributions). With no preferences the samples are
  // uniform in the unit ball. Throws InvalidArgument when dim < 1 or
  // dim > 10000, or a preference has the wrong dimension or non-finite
  // features.
  Belief Sample(int dim, const std::vector<Preference>& preferences) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

}  // namespace cred
