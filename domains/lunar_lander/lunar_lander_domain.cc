#include "domains/lunar_lander/lunar_lander_domain.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "common/check.h"
#include "common/seed.h"

namespace cred {
namespace {
using C = LanderConstants;
// Points drawn per trajectory: M of them fit a plan result in one datagram.
constexpr int kMaxDrawnPoints = 150;
}  // namespace

LunarLanderDomain::LunarLanderDomain(const Options& options)
    : options_(options), terrain_(MakeLanderTerrain(options.seed)), planner_(options.planner) {
  CRED_CHECK_ARG(std::isfinite(options.turbulence_power) && options.turbulence_power >= 0.0 &&
                     options.turbulence_power <= 5.0,
                 "turbulence_power = " << options.turbulence_power << " is outside [0, 5]");
  CRED_CHECK_ARG(std::isfinite(options.default_wind_power) && options.default_wind_power >= 1.0 &&
                     options.default_wind_power <= 20.0,
                 "default_wind_power = " << options.default_wind_power << " is outside [1, 20]");
  CRED_CHECK_ARG(options.range_environments >= 1 && options.range_weights >= 0 && options.range_rollouts >= 0,
                 "feature-range sample counts must be >= 0 (environments >= 1)");
  parameter_space_.names = {"wind_power"};
  parameter_space_.descriptions = {
      "peak wind force on x while airborne, tanh(sin(0.02k) + sin(0.01 pi k)) times this at step k"};
  parameter_space_.lower = Eigen::VectorXd::Constant(1, 1.0);
  parameter_space_.upper = Eigen::VectorXd::Constant(1, 20.0);
}

Eigen::VectorXd LunarLanderDomain::default_theta() const {
  return Eigen::VectorXd::Constant(1, options_.default_wind_power);
}

std::shared_ptr<const Environment> LunarLanderDomain::MakeEnvironment(const Eigen::VectorXd& theta) const {
  CRED_CHECK_ARG(parameter_space_.Contains(theta),
                 "theta = [" << theta.transpose() << "] must be one finite wind power in [1, 20]");
  return std::make_shared<LunarLanderEnvironment>(theta);
}

const LunarLanderEnvironment& LunarLanderDomain::Cast(const Environment& env) const {
  const auto* lander = dynamic_cast<const LunarLanderEnvironment*>(&env);
  CRED_CHECK_ARG(lander != nullptr, "the environment was not made by a lunar-lander domain");
  return *lander;
}

LunarLanderSimulator::Options LunarLanderDomain::SimulatorOptions(const Environment& env) const {
  LunarLanderSimulator::Options o;
  o.seed = options_.seed;
  o.wind_power = Cast(env).wind_power();
  o.turbulence_power = options_.turbulence_power;
  return o;
}

Trajectory LunarLanderDomain::ToTrajectory(const LanderRollout& rollout) const {
  Trajectory t;
  t.features = rollout.features;
  // Every stride-th step and the last.
  const int n = static_cast<int>(rollout.path.size());
  const int stride = std::max(1, (n + kMaxDrawnPoints - 1) / kMaxDrawnPoints);
  for (int i = 0; i < n; i += stride) {
    t.path.push_back(rollout.path[i]);
    t.states.push_back(i);  // the step index of the point
  }
  if (n > 0 && t.states.back() != n - 1) {
    t.path.push_back(rollout.path.back());
    t.states.push_back(n - 1);
  }
  t.reached_goal = rollout.landed;
  t.note = rollout.note;
  return t;
}

Trajectory LunarLanderDomain::Plan(const Environment& env, const Eigen::VectorXd& w) const {
  CRED_CHECK_ARG(w.size() == 2, "w has " << w.size() << " entries, the lunar-lander features 2");
  CRED_CHECK_ARG(w.allFinite(), "w has a non-finite entry");
  return ToTrajectory(planner_.Plan(SimulatorOptions(env), w).rollout);
}

std::vector<Trajectory> LunarLanderDomain::RandomRollouts(const Environment& env, int count, uint64_t seed) const {
  CRED_CHECK_ARG(count >= 0 && count <= 100000, "count = " << count << " is outside [0, 100000]");
  const LunarLanderSimulator::Options sim = SimulatorOptions(env);
  std::vector<Trajectory> rollouts;
  for (int k = 0; k < count; ++k) {
    LanderRolloutOptions o;
    o.epsilon = 1.0;  // every action random
    o.seed = DeriveSeed(seed, static_cast<uint64_t>(k));
    Trajectory t = ToTrajectory(RunLanderRollout(sim, [](const LunarLanderSimulator&, int) { return LanderAction{}; }, o));
    if (!t.reached_goal) t.note = "random actions; " + t.note;
    rollouts.push_back(std::move(t));
  }
  return rollouts;
}

Trajectory LunarLanderDomain::EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w, double epsilon,
                                                   uint64_t seed) const {
  CRED_CHECK_ARG(std::isfinite(epsilon) && epsilon >= 0.0 && epsilon <= 1.0,
                 "epsilon = " << epsilon << " is outside [0, 1]");
  CRED_CHECK_ARG(w.size() == 2 && w.allFinite(), "w must be 2 finite numbers, got " << w.size() << " entries");
  const LunarLanderSimulator::Options sim = SimulatorOptions(env);
  const LandingController::Params controller = PlannedController(sim, w);
  LanderRolloutOptions o;
  o.epsilon = epsilon;
  o.seed = seed;
  return ToTrajectory(FlyController(sim, controller, o));
}

LandingController::Params LunarLanderDomain::PlannedController(const LunarLanderSimulator::Options& sim,
                                                               const Eigen::VectorXd& w) const {
  // Everything else the plan depends on is fixed by the domain's options.
  return plans_.GetOrCompute({sim.wind_power, w[0], w[1]}, [&] { return planner_.Plan(sim, w).params; });
}

FeatureRanges LunarLanderDomain::feature_ranges() const {
  std::call_once(ranges_once_, [this] {
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(2, std::numeric_limits<double>::infinity());
    Eigen::VectorXd hi = -lo;
    const int n = options_.range_environments;
    for (int i = 0; i < n; ++i) {
      const double wind = n == 1 ? options_.default_wind_power : 1.0 + 19.0 * i / (n - 1);
      const auto env = MakeEnvironment(Eigen::VectorXd::Constant(1, wind));
      std::vector<Trajectory> samples = RandomRollouts(*env, options_.range_rollouts, 7 + i);
      for (int j = 0; j < options_.range_weights; ++j) {
        const double a = 6.283185307179586 * j / options_.range_weights;
        samples.push_back(Plan(*env, Eigen::Vector2d(std::cos(a), std::sin(a))));
      }
      for (const Trajectory& t : samples) {
        lo = lo.cwiseMin(t.features);
        hi = hi.cwiseMax(t.features);
      }
    }
    for (int c = 0; c < 2; ++c) {
      if (!(lo[c] <= hi[c])) lo[c] = hi[c] = 0.0;
      if (hi[c] - lo[c] < 1e-9) hi[c] = lo[c] + 1.0;
    }
    ranges_ = {lo, hi};
  });
  return ranges_;
}

std::string LunarLanderDomain::DrawSvg(const Environment& env,
                                       const std::vector<const Trajectory*>& trajectories) const {
  CRED_CHECK_ARG(trajectories.size() <= 2, "at most two trajectories (A and B), got " << trajectories.size());
  const double wind = Cast(env).wind_power();
  const double px = C::kScale;  // SVG pixels per world unit, Gymnasium's viewport
  auto X = [&](double x) { return x * px; };
  auto Y = [&](double y) { return (C::kHeight - y) * px; };
  std::ostringstream svg;
  svg << std::fixed << std::setprecision(1);
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"600\" height=\"440\" viewBox=\"0 0 600 440\">\n"
      << "<rect width=\"600\" height=\"400\" fill=\"#10131c\"/>\n";
  svg << "<polygon fill=\"#8a8a8a\" points=\"" << X(0) << "," << Y(0);
  for (int i = 0; i < C::kChunks; ++i) svg << " " << X(terrain_.x[i]) << "," << Y(terrain_.y[i]);
  svg << " " << X(C::kWidth) << "," << Y(0) << "\"/>\n";
  svg << "<line x1=\"" << X(terrain_.helipad_x1) << "\" y1=\"" << Y(terrain_.helipad_y) << "\" x2=\""
      << X(terrain_.helipad_x2) << "\" y2=\"" << Y(terrain_.helipad_y)
      << "\" stroke=\"#f2c500\" stroke-width=\"4\"/>\n";
  for (double fx : {terrain_.helipad_x1, terrain_.helipad_x2})
    svg << "<line x1=\"" << X(fx) << "\" y1=\"" << Y(terrain_.helipad_y) << "\" x2=\"" << X(fx) << "\" y2=\""
        << Y(terrain_.helipad_y + 50.0 / C::kScale) << "\" stroke=\"#ffffff\" stroke-width=\"1.5\"/>\n";
  // Wind: an arrow whose length is proportional to the peak force.
  const double len = 8.0 + 6.0 * wind;
  svg << "<line x1=\"20\" y1=\"25\" x2=\"" << 20 + len << "\" y2=\"25\" stroke=\"#7fd3ff\" stroke-width=\"3\"/>"
      << "<polygon fill=\"#7fd3ff\" points=\"" << 20 + len + 8 << ",25 " << 20 + len << ",19 " << 20 + len
      << ",31\"/>\n<text x=\"20\" y=\"50\" fill=\"#7fd3ff\" font-family=\"sans-serif\" font-size=\"13\">wind power "
      << std::setprecision(2) << wind << " (gusts both ways)</text>\n"
      << std::setprecision(1);
  const char* colours[2] = {"#4d9dff", "#ff4dd2"};
  const char* dashes[2] = {"", " stroke-dasharray=\"6,4\""};
  const char* labels[2] = {"A", "B"};
  for (size_t k = 0; k < trajectories.size(); ++k) {
    const Trajectory* t = trajectories[k];
    if (t == nullptr || t->path.empty()) continue;  // a slot left out
    svg << "<g id=\"trajectory-" << labels[k] << "\">\n<polyline fill=\"none\" stroke=\""
        << colours[k] << "\" stroke-width=\"2.5\"" << dashes[k] << " points=\"";
    for (const Eigen::Vector2d& p : t->path) svg << X(p.x()) << "," << Y(p.y()) << " ";
    svg << "\"/>\n<circle cx=\"" << X(t->path.back().x()) << "\" cy=\"" << Y(t->path.back().y())
        << "\" r=\"5\" fill=\"" << colours[k] << "\"/>\n";
    // The landing replayed in real time from its recorded states (the step
    // index of each point, kFps steps a second), then held 1 s, on repeat.
    if (t->states.size() == t->path.size() && t->path.size() >= 2) {
      const double seconds = (t->states.back() - t->states.front()) / C::kFps;
      std::ostringstream key_times;
      key_times << std::setprecision(4);
      for (size_t i = 0; i < t->states.size(); ++i) {
        key_times << (i ? ";" : "")
                  << (t->states[i] - t->states.front()) / C::kFps / (seconds + 1.0);
      }
      svg << "<g class=\"lander\"><rect x=\"-7\" y=\"-6\" width=\"14\" height=\"10\" rx=\"2\" fill=\""
          << colours[k] << "\" stroke=\"#ffffff\"/><line x1=\"-6\" y1=\"4\" x2=\"-9\" y2=\"10\" stroke=\"#ffffff\"/>"
          << "<line x1=\"6\" y1=\"4\" x2=\"9\" y2=\"10\" stroke=\"#ffffff\"/>"
          << "<animateMotion dur=\"" << seconds + 1.0 << "s\" repeatCount=\"indefinite\" calcMode=\"linear\" "
          << "keyPoints=\"";
      // keyPoints follow the path's points by length; the times are the states'.
      std::vector<double> along(1, 0.0);
      for (size_t i = 1; i < t->path.size(); ++i) {
        along.push_back(along.back() + std::hypot(X(t->path[i].x()) - X(t->path[i - 1].x()),
                                                  Y(t->path[i].y()) - Y(t->path[i - 1].y())));
      }
      std::ostringstream key_points;
      key_points << std::setprecision(4);
      for (size_t i = 0; i < along.size(); ++i) {
        key_points << (i ? ";" : "") << (along.back() > 0 ? along[i] / along.back() : 0.0);
      }
      svg << key_points.str() << ";1\" keyTimes=\"" << key_times.str() << ";1\" path=\"M";
      for (const Eigen::Vector2d& p : t->path) svg << " " << X(p.x()) << "," << Y(p.y());
      svg << "\"/></g>\n";
    }
    svg << "<text x=\"" << 20 + 150 * k << "\" y=\"425\" fill=\"" << colours[k]
        << "\" font-family=\"sans-serif\" font-size=\"14\">" << labels[k]
        << (t->reached_goal ? " lands" : " fails") << "</text>\n</g>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace cred
