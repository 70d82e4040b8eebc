#pragma once
// A unit of planning work: what the designer asks of a planner (in-process
// thread or remote planner worker) and the one function that executes it, so
// local and distributed planning give identical trajectories.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/domain.h"

namespace cred {

struct PlanJob {
  enum class Kind : int8_t {
    kOptimal = 0,        // one best trajectory per row of `weights`
    kRandomRollouts = 1, // `count` random rollouts (weights unused)
    kEpsilonGreedy = 2,  // one ε-greedy rollout per row of `weights`
  };
  Kind kind = Kind::kOptimal;
  Eigen::VectorXd theta;    // the environment
  Eigen::MatrixXd weights;  // rows: reward weights w (feature_dim columns)
  int count = 0;            // kRandomRollouts only
  double epsilon = 0.25;    // kEpsilonGreedy only
  uint64_t seed = 0;        // kRandomRollouts / kEpsilonGreedy
};

// Checks the job against the domain (θ in Θ, weight dimension, finite values,
// sane sizes); throws InvalidArgument saying what is wrong.
void ValidatePlanJob(const Domain& domain, const PlanJob& job);

// The trajectories the job makes: `count` rollouts, or one per row of weights.
inline int PlanJobSize(const PlanJob& job) {
  return job.kind == PlanJob::Kind::kRandomRollouts ? job.count
                                                    : static_cast<int>(job.weights.rows());
}

// Validates and executes the job. Thread-safe (Domain planning is pure).
std::vector<Trajectory> ExecutePlanJob(const Domain& domain, const PlanJob& job);

// Planner workers' and the designer's limit on one job's size.
constexpr int kMaxWeightsPerJob = 512;
constexpr int kMaxRolloutsPerJob = 4096;
// Rollout i of a job uses seed + i * kRolloutSeedStride.
constexpr uint64_t kRolloutSeedStride = 7919;

}  // namespace cred
