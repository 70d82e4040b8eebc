#pragma once
// The query methods of the paper (DESIGN.md section 5), each a pair of
// strategies: how the round's environment θ is chosen, and how candidate
// trajectories are generated in it.

#include <optional>
#include <string>
#include <vector>

namespace cred {

enum class Method { kCred, kCr, kCrDr, kRr, kRrDr, kMbp, kMbpEd, kMbpDr };

enum class EnvironmentStrategy {
  kFixed,                 // the domain's default environment
  kBayesianOptimization,  // environment design
  kRandom,                // domain randomisation: uniform θ
};

enum class TrajectoryStrategy {
  kCounterfactual,    // plan for M diverse belief samples
  kRandomRollouts,    // random rollouts, no goal constraint
  kMeanBeliefPolicy,  // ε-greedy rollouts of the policy for the belief mean
};

EnvironmentStrategy EnvironmentStrategyOf(Method method);
TrajectoryStrategy TrajectoryStrategyOf(Method method);

// "CRED", "CR", "CR-DR", "RR", "RR-DR", "MBP", "MBP-ED", "MBP-DR".
std::string MethodName(Method method);
// The method named, case-insensitively and with '_' for '-'; nullopt for
// none.
std::optional<Method> FindMethod(const std::string& name);
// Every method's name, in AllMethods() order, comma-separated.
std::string MethodNames();
// FindMethod, or InvalidArgument listing the valid names.
Method ParseMethod(const std::string& name);
const std::vector<Method>& AllMethods();

}  // namespace cred
