#pragma once
// The Boltzmann preference likelihood P(A ≻ B | w) = σ(β·wᵀ(Φ_A − Φ_B)) and
// the answer encoding I = sign(wᵀ(Φ_A − Φ_B)) of the paper.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace cred {

// A person's answer to "do you prefer trajectory A or B?". The values are the
// paper's I = sign(wᵀ(Φ_A − Φ_B)): +1 when A is preferred, −1 when B is.
enum class Answer : int8_t { kA = 1, kB = -1 };

// "A" / "B" (also lower case, surrounding whitespace ignored). Anything else
// throws InvalidArgument quoting the text.
Answer ParseAnswer(const std::string& text);
// "A" or "B".
std::string FormatAnswer(Answer answer);
// From the wire encoding (+1 / −1, e.g. an LCM int8); anything else throws.
Answer AnswerFromCode(int code);
// +1 for kA, −1 for kB.
inline int AnswerSign(Answer answer) { return static_cast<int>(answer); }

// One answered query: the features of both trajectories and the answer.
struct Preference {
  Eigen::VectorXd phi_a;
  Eigen::VectorXd phi_b;
  Answer answer = Answer::kA;
};

// log σ(x), exact for all finite x (no overflow, no log(0)).
double LogSigmoid(double x);
// σ(x) without overflow.
double Sigmoid(double x);

// P(A ≻ B | w) = σ(β·wᵀ(Φ_A − Φ_B)).
double PreferenceProbability(const Eigen::VectorXd& w, const Eigen::VectorXd& phi_a,
                             const Eigen::VectorXd& phi_b, double beta = 1.0);

// The log-likelihood Σₖ log σ(β·Iₖ·wᵀ(Φ_Aₖ − Φ_Bₖ)) of a set of answers.
// Construction validates the answers once and stacks the answer-signed feature
// differences Iₖ(Φ_Aₖ − Φ_Bₖ) into a K×d matrix, so evaluating one w is a
// K-row matrix–vector product and evaluating S weights is one matrix product.
class PreferenceLikelihood {
 public:
  // Throws InvalidArgument when dim < 1, beta is not finite and positive, or a
  // preference has features of another dimension or non-finite features.
  PreferenceLikelihood(int dim, const std::vector<Preference>& preferences,
                       double beta = 1.0);

  // Log-likelihood of one weight vector (size dim, finite).
  double LogLikelihood(const Eigen::VectorXd& w) const;
  // Log-likelihood of each row of an S×dim matrix of weights: an S-vector.
  Eigen::VectorXd BatchLogLikelihood(const Eigen::MatrixXd& weights) const;

  // The K×d answer matrix: row k is Iₖ(Φ_Aₖ − Φ_Bₖ).
  const Eigen::MatrixXd& answer_matrix() const { return answer_matrix_; }
  int dim() const { return dim_; }
  int num_answers() const { return static_cast<int>(answer_matrix_.rows()); }
  double beta() const { return beta_; }

 private:
  friend class BeliefSampler;  // uses the unchecked evaluation in its inner loop
  // Σ log σ(β·A·w) with caller-provided scratch of size K; no validation.
  double LogLikelihoodUnchecked(const Eigen::VectorXd& w, Eigen::VectorXd* scratch) const;

  int dim_;
  double beta_;
  Eigen::MatrixXd answer_matrix_;
};

// One-shot conveniences over PreferenceLikelihood.
double LogLikelihood(const Eigen::VectorXd& w, const std::vector<Preference>& preferences,
                     double beta = 1.0);
Eigen::VectorXd BatchLogLikelihood(const Eigen::MatrixXd& weights,
                                   const std::vector<Preference>& preferences,
                                   double beta = 1.0);

}  // namespace cred
