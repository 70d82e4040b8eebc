#pragma once
// The domain interface: everything the environment designer, the planner
// workers and the experiments need from a domain, without knowing which one it
// is (navigation, Lunar Lander, tabletop). In the spirit of OMPL's planners:
// small, abstract, and pure, so workers can plan concurrently.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cred {

// The environment parameter space Θ: a box, one named coordinate per entry.
struct ParameterSpace {
  std::vector<std::string> names;         // short name of each coordinate
  std::vector<std::string> descriptions;  // what each coordinate means
  Eigen::VectorXd lower;                  // inclusive lower bounds
  Eigen::VectorXd upper;                  // inclusive upper bounds
  int dim() const { return static_cast<int>(lower.size()); }
  // True when theta has dim() finite entries inside [lower, upper].
  bool Contains(const Eigen::VectorXd& theta) const {
    if (theta.size() != lower.size() || !theta.allFinite()) return false;
    return (theta.array() >= lower.array()).all() && (theta.array() <= upper.array()).all();
  }
};

// Per-feature ranges [lower, upper] spanning the feature values seen in the
// domain's environments; the accuracy metric's grid covers this box.
struct FeatureRanges {
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
};

// A trajectory as the rest of the system sees it: its feature vector Φ(ξ, θ),
// a 2-D polyline for drawing, and the domain's own state ids (e.g. OSM node
// ids on navigation) so that a domain can redraw or re-evaluate it.
struct Trajectory {
  Eigen::VectorXd features;
  std::vector<Eigen::Vector2d> path;  // drawing coordinates, domain units
  std::vector<int64_t> states;        // domain-specific state ids, may be empty
  bool reached_goal = false;          // false: the planner could not reach it
  std::string note;                   // why, when !reached_goal (else empty)
};

// An environment built from θ. Opaque: only the domain that made it reads it.
class Environment {
 public:
  virtual ~Environment() = default;
  virtual const Eigen::VectorXd& theta() const = 0;
};

class Domain {
 public:
  virtual ~Domain() = default;

  virtual std::string name() const = 0;
  virtual const ParameterSpace& parameter_space() const = 0;
  virtual const std::vector<std::string>& feature_names() const = 0;
  int feature_dim() const { return static_cast<int>(feature_names().size()); }

  // The fixed environment used by methods without environment design.
  virtual Eigen::VectorXd default_theta() const = 0;

  // Builds the environment for θ; throws InvalidArgument when θ is outside Θ,
  // has the wrong dimension or is not finite.
  virtual std::shared_ptr<const Environment> MakeEnvironment(
      const Eigen::VectorXd& theta) const = 0;

  // The best trajectory for reward wᵀΦ in env. Pure and thread-safe.
  // Throws InvalidArgument when w has the wrong dimension or is not finite.
  virtual Trajectory Plan(const Environment& env, const Eigen::VectorXd& w) const = 0;

  // `count` random rollouts (no goal constraint), reproducible from seed.
  virtual std::vector<Trajectory> RandomRollouts(const Environment& env, int count,
                                                 uint64_t seed) const = 0;

  // One rollout of the policy for w that takes a random action with
  // probability epsilon at each step, reproducible from seed.
  virtual Trajectory EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w,
                                          double epsilon, uint64_t seed) const = 0;

  virtual FeatureRanges feature_ranges() const = 0;

  // The ground-truth w of the paper's user study in this domain (unit
  // length), or empty when the domain has none.
  virtual Eigen::VectorXd user_study_weights() const { return {}; }

  // The β of the Boltzmann likelihood σ(β·wᵀΔΦ) that the belief and the
  // information gain assume when a session sets none. The likelihood sees
  // only β·Φ, so this completes the domain's feature units: large enough
  // that an answer about two plans is informative, small enough that it is
  // not certain (docs/algorithm.md).
  virtual double likelihood_beta() const { return 1.0; }

  // The unit of each feature, for people reading feature values ("" where a
  // feature has none); empty when the domain does not say.
  virtual std::vector<std::string> feature_units() const { return {}; }

  // An SVG picture of env with up to two trajectories (drawn as A and B). A
  // null entry leaves its slot out: {nullptr, &b} draws B alone, as B.
  virtual std::string DrawSvg(const Environment& env,
                              const std::vector<const Trajectory*>& trajectories) const = 0;

  // A rendered picture (PNG bytes) of env with the trajectories, as a camera
  // would see it, as DrawSvg takes them; "" when the domain has none, or
  // cannot render on this machine. Slow (a renderer per call): not for loops.
  virtual std::string DrawPicturePng(const Environment& /*env*/,
                                     const std::vector<const Trajectory*>& /*trajectories*/) const {
    return {};
  }
};

}  // namespace cred
