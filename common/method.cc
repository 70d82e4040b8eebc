#include "common/method.h"

#include <algorithm>
#include <cctype>

#include "common/check.h"

namespace cred {

EnvironmentStrategy EnvironmentStrategyOf(Method method) {
  switch (method) {
    case Method::kCred:
    case Method::kMbpEd:
      return EnvironmentStrategy::kBayesianOptimization;
    case Method::kCrDr:
    case Method::kRrDr:
    case Method::kMbpDr:
      return EnvironmentStrategy::kRandom;
    case Method::kCr:
    case Method::kRr:
    case Method::kMbp:
      break;
  }
  return EnvironmentStrategy::kFixed;
}

TrajectoryStrategy TrajectoryStrategyOf(Method method) {
  switch (method) {
    case Method::kRr:
    case Method::kRrDr:
      return TrajectoryStrategy::kRandomRollouts;
    case Method::kMbp:
    case Method::kMbpEd:
    case Method::kMbpDr:
      return TrajectoryStrategy::kMeanBeliefPolicy;
    case Method::kCred:
    case Method::kCr:
    case Method::kCrDr:
      break;
  }
  return TrajectoryStrategy::kCounterfactual;
}

const std::vector<Method>& AllMethods() {
  static const std::vector<Method> kAll = {Method::kCred, Method::kCr,   Method::kCrDr,
                                           Method::kRr,   Method::kRrDr, Method::kMbp,
                                           Method::kMbpEd, Method::kMbpDr};
  return kAll;
}

std::string MethodName(Method method) {
  switch (method) {
    case Method::kCred: return "CRED";
    case Method::kCr: return "CR";
    case Method::kCrDr: return "CR-DR";
    case Method::kRr: return "RR";
    case Method::kRrDr: return "RR-DR";
    case Method::kMbp: return "MBP";
    case Method::kMbpEd: return "MBP-ED";
    case Method::kMbpDr: return "MBP-DR";
  }
  return "?";
}

std::optional<Method> FindMethod(const std::string& name) {
  std::string key = name;
  std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) {
    return c == '_' ? '-' : static_cast<char>(std::toupper(c));
  });
  for (Method m : AllMethods()) {
    if (MethodName(m) == key) return m;
  }
  return std::nullopt;
}

std::string MethodNames() {
  std::string names;
  for (Method m : AllMethods()) names += (names.empty() ? "" : ", ") + MethodName(m);
  return names;
}

Method ParseMethod(const std::string& name) {
  const std::optional<Method> method = FindMethod(name);
  CRED_CHECK_ARG(method.has_value(), "unknown method '" << name << "' (valid: " << MethodNames() << ")");
  return *method;
}

}  // namespace cred
