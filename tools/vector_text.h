#pragma once
// Comma-separated vectors on the command line of the drawing tools.

#include <Eigen/Core>
#include <sstream>
#include <string>
#include <vector>

namespace cred::tools {

inline Eigen::VectorXd ToVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// "v0,v1,…" with the stream's default precision.
inline std::string Format(const Eigen::VectorXd& v) {
  std::ostringstream out;
  for (Eigen::Index i = 0; i < v.size(); ++i) out << (i ? "," : "") << v[i];
  return out.str();
}

}  // namespace cred::tools
