#include "common/belief.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>

#include "common/check.h"

namespace cred {
namespace {

// Uniform and standard normal draws written out so that a seed gives the same
// chain with any standard library (std::*_distribution are implementation-
// defined; std::mt19937_64's output is not).
class Draws {
 public:
  explicit Draws(uint64_t seed) : engine_(seed) {}

  // Uniform on (0, 1]: never 0, so log(u) is finite.
  double UniformOpenClosed() {
    return (static_cast<double>(engine_() >> 11) + 1.0) * 0x1.0p-53;
  }

  // Marsaglia's polar method; the second value of each pair is kept.
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * (static_cast<double>(engine_() >> 11) * 0x1.0p-53) - 1.0;
      v = 2.0 * (static_cast<double>(engine_() >> 11) * 0x1.0p-53) - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double factor = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * factor;
    has_spare_ = true;
    return u * factor;
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// ESS of one coordinate (see EffectiveSampleSize in belief.h).
double CoordinateEss(const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size();
  const Eigen::VectorXd centred = x.array() - x.mean();
  const double gamma0 = centred.squaredNorm() / static_cast<double>(n);
  if (!(gamma0 > 0.0)) return 1.0;
  auto rho = [&](Eigen::Index lag) {
    if (lag >= n) return 0.0;
    return centred.head(n - lag).dot(centred.tail(n - lag)) / static_cast<double>(n) / gamma0;
  };
  double tau = -1.0;
  for (Eigen::Index m = 0; 2 * m < n; ++m) {
    const double pair = rho(2 * m) + rho(2 * m + 1);
    if (!(pair > 0.0)) break;
    tau += 2.0 * pair;
  }
  const double s = static_cast<double>(n);
  const double cap = s * std::max(1.0, std::log10(s));
  return tau > 0.0 ? std::min(s / tau, cap) : cap;
}

}  // namespace

namespace internal {

bool SmallCholesky(int d, const double* a, double* work, double* l) {
  double* m = work;
  for (int j = 0; j < d; ++j) {
    for (int i = j; i < d; ++i) m[i + j * d] = a[i + j * d];
  }
  for (int k = 0; k < d; ++k) {
    // Eigen: x = a_kk − ‖L(k, 0:k)‖², summed left to right.
    double x = m[k + k * d];
    if (k > 0) {
      double norm = m[k] * m[k];
      for (int j = 1; j < k; ++j) norm += m[k + j * d] * m[k + j * d];
      x -= norm;
    }
    if (x <= 0.0) return false;
    x = std::sqrt(x);
    m[k + k * d] = x;
    // Eigen: L(k+1:, k) = (a(k+1:, k) − L(k+1:, 0:k)·L(k, 0:k)ᵀ) / x, each
    // product summed from column 0 on.
    for (int i = k + 1; i < d; ++i) {
      if (k > 0) {
        double dot = m[i] * m[k];
        for (int j = 1; j < k; ++j) dot += m[i + j * d] * m[k + j * d];
        m[i + k * d] -= dot;
      }
      m[i + k * d] /= x;
    }
  }
  for (int j = 0; j < d; ++j) {
    for (int i = j; i < d; ++i) l[i + j * d] = m[i + j * d];
  }
  return true;
}

void SmallProposal(int d, const double* x, const double* l, const double* z, double* y) {
  // Eigen adds column i of L, times z_i, to x in the order i = 0, 1, ...
  for (int r = 0; r < d; ++r) {
    double v = x[r];
    for (int i = 0; i <= r; ++i) v += z[i] * l[r + i * d];
    y[r] = v;
  }
}

}  // namespace internal

double EffectiveSampleSize(const Eigen::MatrixXd& chain) {
  CRED_CHECK_ARG(chain.rows() >= 1 && chain.cols() >= 1,
                 "the chain is empty (" << chain.rows() << "x" << chain.cols() << ")");
  CRED_CHECK_ARG(chain.allFinite(), "the chain is not finite");
  double total = 0.0;
  for (Eigen::Index j = 0; j < chain.cols(); ++j) total += CoordinateEss(chain.col(j));
  return total / static_cast<double>(chain.cols());
}

BeliefSampler::BeliefSampler(Options options) : options_(options) {
  const Options& o = options_;
  CRED_CHECK_ARG(o.num_samples >= 1, "num_samples must be at least 1, got " << o.num_samples);
  CRED_CHECK_ARG(o.burn_in >= 0, "burn_in must be non-negative, got " << o.burn_in);
  CRED_CHECK_ARG(o.thin >= 1, "thin must be at least 1, got " << o.thin);
  CRED_CHECK_ARG(static_cast<int64_t>(o.num_samples) * o.thin + o.burn_in <= int64_t{1} << 40,
                 "burn_in + num_samples * thin is too large");
  CRED_CHECK_ARG(std::isfinite(o.beta) && o.beta > 0.0,
                 "beta must be finite and positive, got " << o.beta);
  CRED_CHECK_ARG(std::isfinite(o.initial_proposal_scale) && o.initial_proposal_scale > 0.0,
                 "initial_proposal_scale must be finite and positive, got "
                     << o.initial_proposal_scale);
  CRED_CHECK_ARG(o.adaptation_start >= 0,
                 "adaptation_start must be non-negative, got " << o.adaptation_start);
  CRED_CHECK_ARG(std::isfinite(o.epsilon) && o.epsilon > 0.0,
                 "epsilon must be finite and positive, got " << o.epsilon);
}

BeliefSampler::BeliefSampler() : BeliefSampler(Options()) {}

Belief BeliefSampler::Sample(int dim, const std::vector<Preference>& preferences) const {
  CRED_CHECK_ARG(dim >= 1 && dim <= 10000, "dim must be in [1, 10000], got " << dim);
  const Options& o = options_;
  const PreferenceLikelihood likelihood(dim, preferences, o.beta);
  Eigen::VectorXd scratch(likelihood.num_answers());
  Draws draws(o.seed);

  const double s_d = 2.4 * 2.4 / dim;
  const int64_t iterations = static_cast<int64_t>(o.num_samples) * o.thin + o.burn_in;

  Eigen::VectorXd x = Eigen::VectorXd::Zero(dim);
  double log_density = likelihood.LogLikelihoodUnchecked(x, &scratch);

  // Running mean and scatter Σ(xᵢ − x̄)(xᵢ − x̄)ᵀ of x₀…x_{t−1} (Welford), so
  // Cov = scatter / (n − 1) costs O(d²) per iteration.
  Eigen::VectorXd running_mean = x;
  Eigen::MatrixXd scatter = Eigen::MatrixXd::Zero(dim, dim);
  int64_t n = 1;

  Eigen::MatrixXd proposal_factor =
      o.initial_proposal_scale * Eigen::MatrixXd::Identity(dim, dim);  // Cholesky of C_t
  Eigen::MatrixXd covariance(dim, dim);
  const bool small = dim <= internal::kSmallDim;
  Eigen::LLT<Eigen::MatrixXd> llt(small ? 0 : dim);
  Eigen::MatrixXd cholesky_work(small ? dim : 0, small ? dim : 0);
  Eigen::VectorXd z(dim), y(dim), delta(dim);

  Belief belief;
  belief.samples.resize(o.num_samples, dim);
  belief.num_answers = likelihood.num_answers();
  int64_t accepted_after_burn_in = 0;
  int kept = 0;

  for (int64_t t = 1; t <= iterations; ++t) {
    if (t > o.adaptation_start && n >= 2) {
      covariance = (s_d / static_cast<double>(n - 1)) * scatter;
      covariance.diagonal().array() += s_d * o.epsilon;
      // ε·I makes C_t positive definite in exact arithmetic; should rounding
      // still break the factorisation, keep the previous proposal.
      if (small) {
        internal::SmallCholesky(dim, covariance.data(), cholesky_work.data(),
                                proposal_factor.data());
      } else {
        llt.compute(covariance);
        if (llt.info() == Eigen::Success) proposal_factor = llt.matrixL();
      }
    }
    for (int i = 0; i < dim; ++i) z[i] = draws.Normal();
    if (small) {
      internal::SmallProposal(dim, x.data(), proposal_factor.data(), z.data(), y.data());
    } else {
      y.noalias() = x + proposal_factor.triangularView<Eigen::Lower>() * z;
    }
    const double u = draws.UniformOpenClosed();
    bool accept = false;
    // The prior is uniform on the ball: outside it the density is zero.
    if (y.squaredNorm() <= 1.0) {
      const double log_density_y = likelihood.LogLikelihoodUnchecked(y, &scratch);
      if (std::log(u) < log_density_y - log_density) {
        accept = true;
        x = y;
        log_density = log_density_y;
      }
    }
    ++n;
    delta = x - running_mean;
    running_mean += delta / static_cast<double>(n);
    scatter.noalias() += delta * (x - running_mean).transpose();

    if (t > o.burn_in) {
      if (accept) ++accepted_after_burn_in;
      if ((t - o.burn_in) % o.thin == 0) belief.samples.row(kept++) = x.transpose();
    }
  }

  belief.mean = belief.samples.colwise().mean().transpose();
  belief.acceptance_rate = static_cast<double>(accepted_after_burn_in) /
                           static_cast<double>(static_cast<int64_t>(o.num_samples) * o.thin);
  belief.effective_sample_size = EffectiveSampleSize(belief.samples);
  return belief;
}

}  // namespace cred
