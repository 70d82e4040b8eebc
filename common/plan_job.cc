#include "common/plan_job.h"

#include "common/check.h"

namespace cred {

void ValidatePlanJob(const Domain& domain, const PlanJob& job) {
  const ParameterSpace& space = domain.parameter_space();
  CRED_CHECK_ARG(job.theta.size() == space.dim(),
                 "theta has dimension " << job.theta.size() << ", domain '" << domain.name()
                                        << "' expects " << space.dim());
  CRED_CHECK_ARG(space.Contains(job.theta), "theta is not finite or lies outside the bounds of Θ");
  switch (job.kind) {
    case PlanJob::Kind::kOptimal:
    case PlanJob::Kind::kEpsilonGreedy:
      CRED_CHECK_ARG(job.weights.rows() >= 1 && job.weights.rows() <= kMaxWeightsPerJob,
                     "a plan job needs 1.." << kMaxWeightsPerJob << " weight vectors, got "
                                            << job.weights.rows());
      CRED_CHECK_ARG(job.weights.cols() == domain.feature_dim(),
                     "weights have dimension " << job.weights.cols() << ", domain '"
                                               << domain.name() << "' has "
                                               << domain.feature_dim() << " features");
      CRED_CHECK_ARG(job.weights.allFinite(), "weights contain NaN or Inf");
      if (job.kind == PlanJob::Kind::kEpsilonGreedy) {
        CRED_CHECK_ARG(job.epsilon >= 0.0 && job.epsilon <= 1.0,
                       "epsilon must be in [0, 1], got " << job.epsilon);
      }
      break;
    case PlanJob::Kind::kRandomRollouts:
      CRED_CHECK_ARG(job.count >= 1 && job.count <= kMaxRolloutsPerJob,
                     "rollout count must be in 1.." << kMaxRolloutsPerJob << ", got " << job.count);
      break;
    default:
      CRED_CHECK_ARG(false, "unknown plan job kind " << static_cast<int>(job.kind));
  }
}

std::vector<Trajectory> ExecutePlanJob(const Domain& domain, const PlanJob& job) {
  ValidatePlanJob(domain, job);
  const auto env = domain.MakeEnvironment(job.theta);
  std::vector<Trajectory> out;
  switch (job.kind) {
    case PlanJob::Kind::kOptimal:
      out.reserve(job.weights.rows());
      for (int i = 0; i < job.weights.rows(); ++i) {
        out.push_back(domain.Plan(*env, job.weights.row(i).transpose()));
      }
      break;
    case PlanJob::Kind::kEpsilonGreedy:
      out.reserve(job.weights.rows());
      for (int i = 0; i < job.weights.rows(); ++i) {
        // Distinct, reproducible streams per rollout of the job.
        out.push_back(domain.EpsilonGreedyRollout(*env, job.weights.row(i).transpose(),
                                                  job.epsilon, job.seed + kRolloutSeedStride * i));
      }
      break;
    case PlanJob::Kind::kRandomRollouts:
      // One seed per rollout index, so a job split across workers gives the
      // same rollouts as the whole job.
      out.reserve(job.count);
      for (int i = 0; i < job.count; ++i) {
        auto one = domain.RandomRollouts(*env, 1, job.seed + kRolloutSeedStride * i);
        out.push_back(std::move(one.at(0)));
      }
      break;
  }
  return out;
}

}  // namespace cred
