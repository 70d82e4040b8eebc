#include "common/likelihood.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "common/check.h"

namespace cred {
namespace {

// log σ(x) = min(x, 0) − log(1 + e^−|x|): the exponent is never positive.
template <typename Derived>
auto LogSigmoidArray(const Eigen::ArrayBase<Derived>& x) {
  return x.min(0.0) - (-x.abs()).exp().log1p();
}

void CheckBeta(double beta) {
  CRED_CHECK_ARG(std::isfinite(beta) && beta > 0.0,
                 "beta must be finite and positive, got " << beta);
}

}  // namespace

Answer ParseAnswer(const std::string& text) {
  size_t begin = 0;
  size_t end = text.size();
  while (begin < end && std::isspace(static_cast<unsigned char>(text[begin]))) ++begin;
  while (end > begin && std::isspace(static_cast<unsigned char>(text[end - 1]))) --end;
  const std::string trimmed = text.substr(begin, end - begin);
  if (trimmed == "A" || trimmed == "a") return Answer::kA;
  if (trimmed == "B" || trimmed == "b") return Answer::kB;
  CRED_CHECK_ARG(false, "an answer is \"A\" or \"B\", got \"" << text << "\"");
  return Answer::kA;  // unreachable: CRED_CHECK_ARG(false, …) throws
}

std::string FormatAnswer(Answer answer) {
  switch (answer) {
    case Answer::kA:
      return "A";
    case Answer::kB:
      return "B";
  }
  CRED_CHECK_ARG(false, "not an Answer: " << static_cast<int>(answer));
  return "";  // unreachable
}

Answer AnswerFromCode(int code) {
  CRED_CHECK_ARG(code == 1 || code == -1,
                 "an answer code is +1 (A preferred) or -1 (B preferred), got " << code);
  return code == 1 ? Answer::kA : Answer::kB;
}

double LogSigmoid(double x) { return std::min(x, 0.0) - std::log1p(std::exp(-std::abs(x))); }

double Sigmoid(double x) {
  if (x >= 0.0) return 1.0 / (1.0 + std::exp(-x));
  const double e = std::exp(x);
  return e / (1.0 + e);
}

double PreferenceProbability(const Eigen::VectorXd& w, const Eigen::VectorXd& phi_a,
                             const Eigen::VectorXd& phi_b, double beta) {
  CheckBeta(beta);
  CRED_CHECK_ARG(w.size() > 0, "w is empty");
  CRED_CHECK_ARG(phi_a.size() == w.size() && phi_b.size() == w.size(),
                 "dimensions differ: w " << w.size() << ", phi_a " << phi_a.size() << ", phi_b "
                                         << phi_b.size());
  CRED_CHECK_ARG(w.allFinite() && phi_a.allFinite() && phi_b.allFinite(),
                 "w and the features must be finite");
  return Sigmoid(beta * w.dot(phi_a - phi_b));
}

PreferenceLikelihood::PreferenceLikelihood(int dim, const std::vector<Preference>& preferences,
                                           double beta)
    : dim_(dim), beta_(beta) {
  CRED_CHECK_ARG(dim >= 1, "dim must be at least 1, got " << dim);
  CheckBeta(beta);
  answer_matrix_.resize(static_cast<Eigen::Index>(preferences.size()), dim);
  for (size_t k = 0; k < preferences.size(); ++k) {
    const Preference& p = preferences[k];
    CRED_CHECK_ARG(p.phi_a.size() == dim && p.phi_b.size() == dim,
                   "preference " << k << " has features of dimension " << p.phi_a.size()
                                 << " and " << p.phi_b.size() << ", expected " << dim);
    CRED_CHECK_ARG(p.phi_a.allFinite() && p.phi_b.allFinite(),
                   "preference " << k << " has non-finite features");
    CRED_CHECK_ARG(p.answer == Answer::kA || p.answer == Answer::kB,
                   "preference " << k << " has an invalid answer "
                                 << static_cast<int>(p.answer));
    answer_matrix_.row(static_cast<Eigen::Index>(k)) =
        static_cast<double>(AnswerSign(p.answer)) * (p.phi_a - p.phi_b).transpose();
  }
}

double PreferenceLikelihood::LogLikelihood(const Eigen::VectorXd& w) const {
  CRED_CHECK_ARG(w.size() == dim_, "w has dimension " << w.size() << ", expected " << dim_);
  CRED_CHECK_ARG(w.allFinite(), "w is not finite");
  Eigen::VectorXd scratch(answer_matrix_.rows());
  return LogLikelihoodUnchecked(w, &scratch);
}

Eigen::VectorXd PreferenceLikelihood::BatchLogLikelihood(const Eigen::MatrixXd& weights) const {
  CRED_CHECK_ARG(weights.cols() == dim_,
                 "weights have " << weights.cols() << " columns, expected " << dim_);
  CRED_CHECK_ARG(weights.allFinite(), "weights are not finite");
  if (answer_matrix_.rows() == 0) return Eigen::VectorXd::Zero(weights.rows());
  // S×K margins from one product; each row sums its K log-sigmoids.
  const Eigen::MatrixXd margins = beta_ * (weights * answer_matrix_.transpose());
  return LogSigmoidArray(margins.array()).rowwise().sum().matrix();
}

double PreferenceLikelihood::LogLikelihoodUnchecked(const Eigen::VectorXd& w,
                                                    Eigen::VectorXd* scratch) const {
  if (answer_matrix_.rows() == 0) return 0.0;
  scratch->noalias() = answer_matrix_ * w;
  return LogSigmoidArray(beta_ * scratch->array()).sum();
}

double LogLikelihood(const Eigen::VectorXd& w, const std::vector<Preference>& preferences,
                     double beta) {
  CRED_CHECK_ARG(w.size() >= 1, "w is empty");
  return PreferenceLikelihood(static_cast<int>(w.size()), preferences, beta).LogLikelihood(w);
}

Eigen::VectorXd BatchLogLikelihood(const Eigen::MatrixXd& weights,
                                   const std::vector<Preference>& preferences, double beta) {
  CRED_CHECK_ARG(weights.cols() >= 1, "weights have no columns");
  return PreferenceLikelihood(static_cast<int>(weights.cols()), preferences, beta)
      .BatchLogLikelihood(weights);
}

}  // namespace cred
