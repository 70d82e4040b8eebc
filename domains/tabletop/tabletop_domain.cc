#include "domains/tabletop/tabletop_domain.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "common/check.h"
#include "common/seed.h"
#include "common/splitmix.h"
#include "domains/tabletop/tabletop_picture.h"
#include "domains/tabletop/tabletop_svg.h"

namespace cred {
namespace {

using D = TabletopDimensions;
constexpr int kLatentDim = 20;
constexpr double kThetaBound = 3.0;

}  // namespace

int TabletopGroupOf(int object) {
  switch (static_cast<TabletopObject>(object)) {
    case TabletopObject::kFruit: return 0;
    case TabletopObject::kGlasses:
    case TabletopObject::kHeadphones:
    case TabletopObject::kPiggyBank: return 1;
    case TabletopObject::kLaptop:
    case TabletopObject::kPhone:
    case TabletopObject::kCamera: return 2;
  }
  CRED_CHECK_ARG(false, "object " << object << " is not a TabletopObject");
}

const std::vector<std::string>& TabletopGroupNames() {
  static const std::vector<std::string> names = {"fruit", "accessories", "electronics"};
  return names;
}

TabletopDomain::TabletopDomain(const Options& options)
    : options_(options), vae_(LayoutVae::Load(options.vae_path)), planner_(options.planner) {
  CRED_CHECK_ARG(options.feature_set == "groups" || options.feature_set == "objects",
                 "feature_set = \"" << options.feature_set << "\" is neither \"groups\" nor \"objects\"");
  CRED_CHECK_ARG(vae_.latent_dim() == kLatentDim,
                 "the layout VAE " << options.vae_path << " has " << vae_.latent_dim() << " latent dimensions, not "
                                   << kLatentDim);
  CRED_CHECK_ARG(options.random_noise.allFinite() && (options.random_noise.array() >= 0).all() &&
                     options.epsilon_noise.allFinite() && (options.epsilon_noise.array() >= 0).all(),
                 "the rollout noise scales must be finite and >= 0");
  CRED_CHECK_ARG(options.repair_iterations >= 0, "repair_iterations must be >= 0");
  CRED_CHECK_ARG(options.range_environments >= 1 && options.range_rollouts >= 0,
                 "feature-range sample counts must be >= 0 (environments >= 1)");
  CheckLayout(options.default_layout);
  per_object_ = options.feature_set == "objects";
  if (per_object_) {
    for (const std::string& n : TabletopObjectNames()) feature_names_.push_back(n);
  } else {
    feature_names_ = TabletopGroupNames();
  }
  feature_names_.push_back("length");
  for (int k = 0; k < kLatentDim; ++k) {
    parameter_space_.names.push_back("z" + std::to_string(k));
    parameter_space_.descriptions.push_back("latent coordinate " + std::to_string(k) +
                                            " of the layout VAE; the table's layout is DecodeLayout(z)");
  }
  parameter_space_.lower = Eigen::VectorXd::Constant(kLatentDim, -kThetaBound);
  parameter_space_.upper = Eigen::VectorXd::Constant(kLatentDim, kThetaBound);
  default_theta_ = vae_.Encode(LayoutOccupancy(options.default_layout))
                       .mean.cwiseMax(-kThetaBound)
                       .cwiseMin(kThetaBound);
  const TabletopLayout decoded = vae_.DecodeLayout(default_theta_);
  CRED_CHECK_ARG(decoded == options.default_layout,
                 "the layout VAE decodes the encoder mean of the default layout "
                     << LayoutToString(options.default_layout) << " to " << LayoutToString(decoded));
}

std::shared_ptr<const Environment> TabletopDomain::MakeEnvironment(const Eigen::VectorXd& theta) const {
  CRED_CHECK_ARG(parameter_space_.Contains(theta), "theta must be " << kLatentDim << " finite numbers in [-"
                                                                    << kThetaBound << ", " << kThetaBound
                                                                    << "], got " << theta.size() << " entries");
  return std::make_shared<TabletopEnvironment>(theta, std::make_shared<const TabletopScene>(vae_.DecodeLayout(theta)));
}

const TabletopEnvironment& TabletopDomain::Cast(const Environment& env) const {
  const auto* tabletop = dynamic_cast<const TabletopEnvironment*>(&env);
  CRED_CHECK_ARG(tabletop != nullptr, "the environment was not made by a tabletop domain");
  return *tabletop;
}

TabletopLayout TabletopDomain::LayoutOf(const Environment& env) const { return Cast(env).layout(); }
const TabletopScene& TabletopDomain::SceneOf(const Environment& env) const { return Cast(env).scene(); }

ChompReward TabletopDomain::RewardFor(const Eigen::VectorXd& w) const {
  CRED_CHECK_ARG(w.size() == feature_dim(), "w has " << w.size() << " entries, the tabletop features " << feature_dim());
  CRED_CHECK_ARG(w.allFinite(), "w has a non-finite entry");
  // CHOMP's reward is in the measurement's units (hover fractions, length
  // over the reference); wᵀΦ in the feature units (waypoint counts, cells) is
  // N times it when each weight is converted, so dividing by N keeps the
  // reward's size relative to CHOMP's smoothness and obstacle terms as tuned
  // while the optimum stays that of wᵀΦ.
  const double n = options_.planner.waypoints;
  const double cells = TabletopMeasurement::ReferenceLength() / D::kCell;
  ChompReward reward;
  for (int o = 0; o < kTabletopObjects; ++o) reward.object_weights[o] = w[per_object_ ? o : TabletopGroupOf(o)];
  reward.length_weight = w[feature_dim() - 1] * cells / n;
  return reward;
}

Eigen::VectorXd TabletopDomain::Features(const TabletopMeasurement& m) const {
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(feature_dim());
  const double n = options_.planner.waypoints;
  for (int o = 0; o < kTabletopObjects; ++o) phi[per_object_ ? o : TabletopGroupOf(o)] += n * m.over[o];
  phi[feature_dim() - 1] = m.length_ratio * TabletopMeasurement::ReferenceLength() / D::kCell;
  return phi;
}

Trajectory TabletopDomain::ToTrajectory(const Eigen::MatrixXd& joints, const TabletopMeasurement& m,
                                        const std::string& collision) const {
  Trajectory t;
  t.features = Features(m);
  for (const Eigen::Vector3d& c : m.cup) t.path.emplace_back(c.x(), c.y());
  for (int j = 0; j < joints.rows(); ++j)
    for (int c = 0; c < 3; ++c) t.states.push_back(std::llround(joints(j, c) * 1e6));
  const bool at_goal = (m.cup.back() - TabletopScene::GoalCup()).norm() < 1e-6;
  t.reached_goal = at_goal && collision.empty();
  if (!at_goal) t.note = "the cup ends away from the goal";
  else if (!collision.empty()) t.note = "collides: " + collision;
  return t;
}

Trajectory TabletopDomain::Plan(const Environment& env, const Eigen::VectorXd& w) const {
  const ChompReward reward = RewardFor(w);
  const TabletopScene& scene = SceneOf(env);
  const ChompPlanner::Summary s = planner_.Plan(scene, reward);
  return ToTrajectory(s.trajectory, s.measurement, s.collision);
}

Trajectory TabletopDomain::Finish(const TabletopScene& scene, Eigen::MatrixXd joints, const char* what) const {
  ChompPlanner::ClipToLimits(&joints);
  const int substeps = planner_.options().substeps;
  std::string collision = FirstCollision(scene, joints, substeps);
  if (!collision.empty() && options_.repair_iterations > 0) {
    // Only the obstacle term: no prior, no reward.
    const ChompPlanner::Summary repaired =
        planner_.Optimize(scene, ChompReward{}, joints, options_.repair_iterations, 0.0, 0.0);
    joints = repaired.trajectory;
    collision = repaired.collision;
  }
  Trajectory t = ToTrajectory(joints, MeasureTrajectory(scene, joints), collision);
  if (!t.reached_goal) t.note = std::string(what) + "; " + t.note;
  return t;
}

std::vector<Trajectory> TabletopDomain::RandomRollouts(const Environment& env, int count, uint64_t seed) const {
  CRED_CHECK_ARG(count >= 0 && count <= 100000, "count = " << count << " is outside [0, 100000]");
  const TabletopScene& scene = SceneOf(env);
  const std::vector<double>& detours = planner_.options().detours;
  const auto [lo, hi] = std::minmax_element(detours.begin(), detours.end());
  std::vector<Trajectory> rollouts;
  for (int k = 0; k < count; ++k) {
    const uint64_t s = DeriveSeed(seed, static_cast<uint64_t>(k));
    SplitMix64 rng(s);
    const double detour = *lo + (*hi - *lo) * rng.Uniform();
    const Eigen::MatrixXd joints =
        planner_.InitialTrajectory(scene, detour) + planner_.SmoothNoise(rng.Next(), options_.random_noise);
    rollouts.push_back(Finish(scene, joints, "random smooth trajectory"));
  }
  return rollouts;
}

Trajectory TabletopDomain::EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w, double epsilon,
                                                uint64_t seed) const {
  CRED_CHECK_ARG(std::isfinite(epsilon) && epsilon >= 0.0 && epsilon <= 1.0,
                 "epsilon = " << epsilon << " is outside [0, 1]");
  const ChompReward reward = RewardFor(w);
  const TabletopScene& scene = SceneOf(env);
  std::vector<double> key(env.theta().data(), env.theta().data() + env.theta().size());
  key.insert(key.end(), w.data(), w.data() + w.size());
  const std::shared_ptr<const ChompPlanner::Summary> kept = plans_.GetOrCompute(
      key, [&] { return std::make_shared<const ChompPlanner::Summary>(planner_.Plan(scene, reward)); });
  const ChompPlanner::Summary& plan = *kept;
  if (epsilon == 0.0) return ToTrajectory(plan.trajectory, plan.measurement, plan.collision);
  const Eigen::MatrixXd joints = plan.trajectory + planner_.SmoothNoise(seed, epsilon * options_.epsilon_noise);
  return Finish(scene, joints, "plan with noise");
}

Eigen::VectorXd TabletopDomain::user_study_weights() const {
  if (per_object_) return {};
  Eigen::VectorXd w(4);
  w << -0.1, -0.1, -2.0, -1.0;
  return w.normalized();
}

FeatureRanges TabletopDomain::feature_ranges() const {
  std::call_once(ranges_once_, [this] {
    const int f = feature_dim();
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(f, std::numeric_limits<double>::infinity());
    Eigen::VectorXd hi = -lo;
    SplitMix64 rng(0x7AB1E);
    for (int i = 0; i < options_.range_environments; ++i) {
      Eigen::VectorXd theta = default_theta_;
      if (i > 0)
        for (int k = 0; k < kLatentDim; ++k) theta[k] = std::clamp(rng.Normal(), -kThetaBound, kThetaBound);
      const auto env = MakeEnvironment(theta);
      std::vector<Trajectory> samples = RandomRollouts(*env, options_.range_rollouts, 11 + i);
      std::vector<Eigen::VectorXd> weights;
      for (int c = 0; c < f; ++c)
        for (double sign : {-1.0, 1.0}) weights.push_back(sign * Eigen::VectorXd::Unit(f, c));
      if (!per_object_) weights.push_back(user_study_weights());
      for (const Eigen::VectorXd& w : weights) samples.push_back(Plan(*env, w));
      for (const Trajectory& t : samples) {
        lo = lo.cwiseMin(t.features);
        hi = hi.cwiseMax(t.features);
      }
    }
    for (int c = 0; c < f; ++c) {
      if (!(lo[c] <= hi[c])) lo[c] = hi[c] = 0.0;
      if (hi[c] - lo[c] < 1e-9) hi[c] = lo[c] + 1.0;
    }
    ranges_ = {lo, hi};
  });
  return ranges_;
}

std::string TabletopDomain::DrawPicturePng(const Environment& env,
                                           const std::vector<const Trajectory*>& trajectories) const {
  if (!OffscreenRenderer::Available()) return {};
  return EncodePng(RenderTabletopPicture(SceneOf(env), trajectories));
}

std::vector<std::string> TabletopDomain::feature_units() const {
  std::vector<std::string> units(feature_names_.size(), "waypoints above");
  units.back() = "cells of 0.24 m";  // length is last
  return units;
}

std::string TabletopDomain::DrawSvg(const Environment& env, const std::vector<const Trajectory*>& trajectories) const {
  CRED_CHECK_ARG(trajectories.size() <= 2, "at most two trajectories (A and B), got " << trajectories.size());
  const TabletopScene& scene = SceneOf(env);
  TabletopDrawing drawing;
  drawing.table_min = Eigen::Vector2d(D::kTableXMin, D::kTableYMin);
  drawing.table_max = Eigen::Vector2d(D::kTableXMax, D::kTableYMax);
  drawing.grid_min = Eigen::Vector2d(D::kGridX0, D::kGridY0);
  drawing.grid_max = drawing.grid_min + Eigen::Vector2d::Constant(kTabletopGridSize * D::kCell);
  drawing.robot_base = Eigen::Vector2d::Zero();
  for (const TabletopPlacedObject& o : scene.objects()) {
    TabletopDrawing::Object d;
    d.name = TabletopObjectNames()[o.object];
    d.group = TabletopGroupNames()[TabletopGroupOf(o.object)];
    d.centre = o.footprint_centre;
    d.half_size = o.footprint_half;
    d.shape = TabletopObjectDrawShape(static_cast<TabletopObject>(o.object));
    drawing.objects.push_back(d);
  }
  for (size_t k = 0; k < trajectories.size(); ++k) {
    // A null trajectory leaves its slot out (an empty path).
    drawing.paths.push_back(trajectories[k] ? trajectories[k]->path : std::vector<Eigen::Vector2d>());
  }
  drawing.caption = LayoutToString(scene.layout());
  return DrawTabletopSvg(drawing);
}

}  // namespace cred
