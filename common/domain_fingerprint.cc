#include "common/domain_fingerprint.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace cred {
namespace {

class Fnv1a {
 public:
  void Bytes(const void* data, size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001b3ULL;
    }
  }
  void Text(const std::string& s) {
    Int(static_cast<int64_t>(s.size()));
    Bytes(s.data(), s.size());
  }
  void Int(int64_t v) { Bytes(&v, sizeof v); }
  void Real(double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 alike
    Bytes(&v, sizeof v);
  }
  void Vector(const Eigen::VectorXd& v) {
    Int(v.size());
    for (Eigen::Index i = 0; i < v.size(); ++i) Real(v[i]);
  }
  void Trajectory(const cred::Trajectory& t) {
    Vector(t.features);
    Int(static_cast<int64_t>(t.states.size()));
    for (int64_t s : t.states) Int(s);
    Int(t.reached_goal ? 1 : 0);
  }
  uint64_t value() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace

std::string DomainFingerprint(const Domain& domain) {
  Fnv1a h;
  h.Text(domain.name());
  for (const std::string& name : domain.feature_names()) h.Text(name);
  const ParameterSpace& space = domain.parameter_space();
  h.Vector(space.lower);
  h.Vector(space.upper);
  const Eigen::VectorXd default_theta = domain.default_theta();
  h.Vector(default_theta);
  const FeatureRanges ranges = domain.feature_ranges();
  h.Vector(ranges.lower);
  h.Vector(ranges.upper);

  const int d = domain.feature_dim();
  Eigen::VectorXd w_first = Eigen::VectorXd::Zero(d);
  w_first[0] = -1.0;
  const Eigen::VectorXd w_mixed = -Eigen::VectorXd::Ones(d) / std::sqrt(static_cast<double>(d));
  const Eigen::VectorXd middle = (space.lower + space.upper) / 2.0;
  for (const Eigen::VectorXd* theta : {&default_theta, &middle}) {
    const auto env = domain.MakeEnvironment(*theta);
    h.Trajectory(domain.Plan(*env, w_first));
    h.Trajectory(domain.Plan(*env, w_mixed));
    if (theta == &default_theta) {
      for (const cred::Trajectory& t : domain.RandomRollouts(*env, 3, 0x5eed)) h.Trajectory(t);
    }
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h.value()));
  return text;
}

}  // namespace cred
