#include "domains/tabletop/chomp_planner.h"

#include <mujoco/mujoco.h>

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/check.h"
#include "common/splitmix.h"

namespace cred {
namespace {

using D = TabletopDimensions;
constexpr double kPi = 3.14159265358979323846;

// Collision spheres on the cup's vertical axis (offset from the cup's centre,
// radius): two cover the cup (r 4 cm, 9 cm tall), two the quill above it.
struct Sphere {
  double dz, radius;
};
constexpr Sphere kSpheres[] = {{-0.02, 0.048}, {0.02, 0.048}, {0.10, 0.02}, {0.18, 0.02}};

double Sigmoid(double a) { return 1.0 / (1.0 + std::exp(-a)); }

}  // namespace

double TabletopMeasurement::ReferenceLength() { return (TabletopScene::GoalCup() - TabletopScene::StartCup()).norm(); }

TabletopMeasurement MeasureTrajectory(const TabletopScene& scene, const Eigen::MatrixXd& trajectory, mjData_* data) {
  CRED_CHECK_ARG(trajectory.cols() == 3 && trajectory.rows() >= 2 && trajectory.allFinite(),
                 "a trajectory is N >= 2 finite rows of 3 joints, got " << trajectory.rows() << " x "
                                                                        << trajectory.cols());
  TabletopScene::DataPtr own;
  if (data == nullptr) data = (own = scene.MakeData()).get();
  TabletopMeasurement m;
  const int n = static_cast<int>(trajectory.rows());
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d q = trajectory.row(j).transpose();
    m.cup.push_back(scene.CupPosition(data, q));
    const int o = scene.ObjectBelowCup(data, q);
    if (o >= 0) m.over[o] += 1.0 / n;
    if (j > 0) m.length_ratio += (m.cup[j] - m.cup[j - 1]).norm();
  }
  m.length_ratio /= TabletopMeasurement::ReferenceLength();
  return m;
}

double RewardOf(const ChompReward& reward, const TabletopMeasurement& m) {
  return reward.object_weights.dot(m.over) + reward.length_weight * m.length_ratio;
}

std::string FirstCollision(const TabletopScene& scene, const Eigen::MatrixXd& trajectory, int substeps,
                           mjData_* data) {
  CRED_CHECK_ARG(substeps >= 1, "substeps = " << substeps << " must be >= 1");
  TabletopScene::DataPtr own;
  if (data == nullptr) data = (own = scene.MakeData()).get();
  std::string what;
  const int n = static_cast<int>(trajectory.rows());
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d a = trajectory.row(j).transpose();
    const Eigen::Vector3d b = trajectory.row(std::min(j + 1, n - 1)).transpose();
    for (int s = 0; s < (j + 1 < n ? substeps : 1); ++s) {
      const double t = static_cast<double>(s) / substeps;
      if (scene.Collisions(data, (1 - t) * a + t * b, 1e-4, &what) > 0)
        return what + " at waypoint " + std::to_string(j) + (s > 0 ? " + " + std::to_string(t) : std::string());
    }
  }
  return {};
}

ChompPlanner::ChompPlanner(const Options& options) : options_(options) {
  CRED_CHECK_ARG(options.waypoints >= 3 && options.waypoints <= 1000,
                 "waypoints = " << options.waypoints << " is outside [3, 1000]");
  CRED_CHECK_ARG(options.iterations >= 0, "iterations = " << options.iterations << " must be >= 0");
  CRED_CHECK_ARG(std::isfinite(options.eta) && options.eta > 0.0, "eta = " << options.eta << " must be > 0");
  CRED_CHECK_ARG(options.smoothness_weight >= 0.0 && options.obstacle_weight >= 0.0 && options.reward_weight >= 0.0,
                 "the weights alpha, lambda, beta must be >= 0");
  CRED_CHECK_ARG(options.clearance > 0.0 && options.kernel_width > 0.0,
                 "clearance and kernel_width must be > 0");
  CRED_CHECK_ARG(options.cruise_height > 0.1 && options.cruise_height <= D::kCupTopHeight,
                 "cruise_height = " << options.cruise_height << " is outside (0.1, " << D::kCupTopHeight << "]");
  CRED_CHECK_ARG(!options.detours.empty(), "at least one initial trajectory (detours) is needed");
  CRED_CHECK_ARG(options.substeps >= 1, "substeps must be >= 1");
  const int n = options.waypoints - 2;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    a(i, i) = 2.0;
    if (i > 0) a(i, i - 1) = a(i - 1, i) = -1.0;
  }
  a_inverse_ = a.inverse();
  noise_factor_ = a_inverse_ / a_inverse_.rowwise().norm().maxCoeff();
}

void ChompPlanner::ClipToLimits(Eigen::MatrixXd* trajectory) {
  const Eigen::Vector3d lo = TabletopScene::JointLower(), hi = TabletopScene::JointUpper();
  for (int j = 0; j < trajectory->rows(); ++j)
    for (int c = 0; c < 3; ++c) (*trajectory)(j, c) = std::clamp((*trajectory)(j, c), lo[c], hi[c]);
}

Eigen::MatrixXd ChompPlanner::InitialTrajectory(const TabletopScene& scene, double detour) const {
  const int n = options_.waypoints;
  const Eigen::Vector3d start = TabletopScene::StartCup(), goal = TabletopScene::GoalCup();
  Eigen::MatrixXd xi(n, 3);
  for (int j = 0; j < n; ++j) {
    const double s = static_cast<double>(j) / (n - 1);
    const double bump = std::sin(kPi * s);
    // Up quickly, level in the middle, down quickly: 1 − (1 − sin πs)³.
    const double lift = 1.0 - std::pow(1.0 - bump, 3);
    const Eigen::Vector3d cup(start.x() + (goal.x() - start.x()) * s, start.y() + detour * bump,
                              start.z() + (options_.cruise_height - start.z()) * lift);
    xi.row(j) = TabletopScene::InverseKinematics(cup).transpose();
  }
  xi.row(0) = scene.start_q().transpose();
  xi.row(n - 1) = scene.goal_q().transpose();
  return xi;
}

Eigen::MatrixXd ChompPlanner::SmoothNoise(uint64_t seed, const Eigen::Vector3d& scale) const {
  SplitMix64 rng(seed);
  const int n = options_.waypoints - 2;
  Eigen::MatrixXd white(n, 3);
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < n; ++i) white(i, c) = rng.Normal();
  Eigen::MatrixXd noise = Eigen::MatrixXd::Zero(options_.waypoints, 3);
  noise.middleRows(1, n) = (noise_factor_ * white) * scale.asDiagonal();
  return noise;
}

double ChompPlanner::Cost(const TabletopScene& scene, mjData_* arm_data, const ChompReward& reward,
                          const Eigen::MatrixXd& xi, double alpha, double beta, Eigen::MatrixXd* gradient) const {
  const int n = static_cast<int>(xi.rows());
  const double eps = options_.clearance, kappa = options_.kernel_width, lambda = options_.obstacle_weight;
  gradient->setZero(n, 3);
  // Prior: ½ Σ ‖q_{j+1} − q_j‖², gradient 2q_j − q_{j−1} − q_{j+1}.
  double prior = 0.0;
  for (int j = 0; j + 1 < n; ++j) prior += 0.5 * (xi.row(j + 1) - xi.row(j)).squaredNorm();
  for (int j = 1; j + 1 < n; ++j) gradient->row(j) += alpha * (2.0 * xi.row(j) - xi.row(j - 1) - xi.row(j + 1));

  std::vector<Eigen::Vector3d> cup(n);
  std::vector<Eigen::Matrix3d> jac(n);
  for (int j = 0; j < n; ++j) cup[j] = TabletopScene::ArmCupPosition(arm_data, xi.row(j).transpose(), &jac[j]);

  const auto& obstacles = scene.obstacles();
  const auto& radii = scene.obstacle_radius();
  const auto& objects = scene.objects();
  double obstacle_cost = 0.0, hover = 0.0, length = 0.0;
  for (int j = 0; j + 1 < n; ++j) length += (cup[j + 1] - cup[j]).norm();
  const double l_ref = TabletopMeasurement::ReferenceLength();
  for (int j = 1; j + 1 < n; ++j) {
    Eigen::Vector3d g_obs = Eigen::Vector3d::Zero(), g_reward = Eigen::Vector3d::Zero();
    for (const Sphere& s : kSpheres) {
      const Eigen::Vector3d c = cup[j] + Eigen::Vector3d(0, 0, s.dz);
      for (size_t k = 0; k < obstacles.size(); ++k) {
        const TabletopPrimitive& o = obstacles[k];
        const double reach = radii[k] + s.radius + eps;
        if ((c - o.pos).squaredNorm() > reach * reach) continue;
        const double d = o.SignedDistance(c) - s.radius;
        if (d >= eps) continue;
        double slope;  // dc/dd
        if (d < 0.0) {
          obstacle_cost += -d + 0.5 * eps;
          slope = -1.0;
        } else {
          obstacle_cost += (eps - d) * (eps - d) / (2.0 * eps);
          slope = -(eps - d) / eps;
        }
        Eigen::Vector3d grad_d;
        const double h = 1e-5;
        for (int a = 0; a < 3; ++a) {
          const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(a);
          grad_d[a] = (o.SignedDistance(c + e) - o.SignedDistance(c - e)) / (2.0 * h);
        }
        g_obs += slope * grad_d;
      }
    }
    // The table's edges as four more obstacles of the cup: the cup stays over the table.
    const double edge[4] = {cup[j].x() - D::kTableXMin, D::kTableXMax - cup[j].x(), cup[j].y() - D::kTableYMin,
                            D::kTableYMax - cup[j].y()};
    const Eigen::Vector3d inward[4] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                       -Eigen::Vector3d::UnitY()};
    for (int e = 0; e < 4; ++e) {
      const double d = edge[e] - D::kCupRadius;
      if (d >= eps) continue;
      obstacle_cost += d < 0.0 ? -d + 0.5 * eps : (eps - d) * (eps - d) / (2.0 * eps);
      g_obs += (d < 0.0 ? -1.0 : -(eps - d) / eps) * inward[e];
    }
    for (int k = 0; k < kTabletopObjects; ++k) {
      const double w = reward.object_weights[k];
      if (w == 0.0) continue;
      const Eigen::Vector2d delta = cup[j].head<2>() - objects[k].footprint_centre;
      const Eigen::Vector2d h = objects[k].footprint_half;
      const double sx = Sigmoid((h.x() - std::abs(delta.x())) / kappa);
      const double sy = Sigmoid((h.y() - std::abs(delta.y())) / kappa);
      hover += w * sx * sy / n;
      const double sign_x = delta.x() > 0 ? 1.0 : (delta.x() < 0 ? -1.0 : 0.0);
      const double sign_y = delta.y() > 0 ? 1.0 : (delta.y() < 0 ? -1.0 : 0.0);
      g_reward.x() += w / n * sy * sx * (1 - sx) * (-sign_x / kappa);
      g_reward.y() += w / n * sx * sy * (1 - sy) * (-sign_y / kappa);
    }
    if (reward.length_weight != 0.0) {
      const Eigen::Vector3d in = cup[j] - cup[j - 1], out = cup[j + 1] - cup[j];
      Eigen::Vector3d dl = Eigen::Vector3d::Zero();
      if (in.norm() > 1e-12) dl += in.normalized();
      if (out.norm() > 1e-12) dl -= out.normalized();
      g_reward += reward.length_weight / l_ref * dl;
    }
    gradient->row(j) += (jac[j].transpose() * (lambda * g_obs - beta * g_reward)).transpose();
  }
  const double surrogate = hover + reward.length_weight * length / l_ref;
  return alpha * prior + lambda * obstacle_cost - beta * surrogate;
}

ChompPlanner::Summary ChompPlanner::Optimize(const TabletopScene& scene, const ChompReward& reward,
                                             const Eigen::MatrixXd& initial, int iterations, double smoothness_scale,
                                             double reward_scale) const {
  TabletopScene::DataPtr data = scene.MakeData();
  return Optimize(scene, data.get(), reward, initial, iterations, smoothness_scale, reward_scale,
                  /*check_collision=*/true);
}

ChompPlanner::Summary ChompPlanner::Optimize(const TabletopScene& scene, mjData_* data, const ChompReward& reward,
                                             const Eigen::MatrixXd& initial, int iterations, double smoothness_scale,
                                             double reward_scale, bool check_collision) const {
  CRED_CHECK_ARG(initial.rows() == options_.waypoints && initial.cols() == 3 && initial.allFinite(),
                 "the initial trajectory must be " << options_.waypoints << " x 3 finite, got " << initial.rows()
                                                   << " x " << initial.cols());
  CRED_CHECK_ARG(reward.object_weights.size() == kTabletopObjects && reward.object_weights.allFinite() &&
                     std::isfinite(reward.length_weight),
                 "the reward needs " << kTabletopObjects << " finite object weights and a finite length weight");
  const auto t0 = std::chrono::steady_clock::now();
  const double alpha = options_.smoothness_weight * smoothness_scale;
  const double beta = options_.reward_weight * reward_scale;
  const int n = options_.waypoints, m = n - 2;
  TabletopScene::DataPtr arm_data = TabletopScene::MakeArmData();
  Eigen::MatrixXd xi = initial, gradient, candidate, candidate_gradient;
  Summary summary;
  double cost = Cost(scene, arm_data.get(), reward, xi, alpha, beta, &gradient);
  summary.initial_cost = cost;
  const Eigen::Vector3d lo = TabletopScene::JointLower(), hi = TabletopScene::JointUpper();
  // The length and obstacle terms are much stiffer than the prior, so η
  // adapts: a step that raises F is undone and retried with 4η; an accepted
  // one relaxes η back towards Options::eta.
  double eta = options_.eta;
  for (int it = 0; it < iterations; ++it) {
    candidate = xi;
    candidate.middleRows(1, m) -= (1.0 / eta) * (a_inverse_ * gradient.middleRows(1, m));
    // CHOMP's joint limits: remove the largest violation with a smooth A⁻¹v correction.
    for (int pass = 0; pass < 3; ++pass) {
      bool violated = false;
      for (int c = 0; c < 3; ++c) {
        Eigen::VectorXd v = Eigen::VectorXd::Zero(m);
        for (int i = 0; i < m; ++i) v[i] = std::clamp(candidate(i + 1, c), lo[c], hi[c]) - candidate(i + 1, c);
        Eigen::Index k;
        if (v.cwiseAbs().maxCoeff(&k) < 1e-12) continue;
        violated = true;
        const Eigen::VectorXd smooth = a_inverse_ * v;
        candidate.col(c).segment(1, m) += smooth * (v[k] / smooth[k]);
      }
      if (!violated) break;
    }
    ClipToLimits(&candidate);
    ++summary.iterations;
    const double candidate_cost = Cost(scene, arm_data.get(), reward, candidate, alpha, beta, &candidate_gradient);
    if (candidate_cost <= cost) {
      xi.swap(candidate);
      gradient.swap(candidate_gradient);
      cost = candidate_cost;
      eta = std::max(options_.eta, eta / 2.0);
    } else {
      eta *= 4.0;
    }
  }
  summary.final_cost = cost;
  summary.trajectory = xi;
  summary.measurement = MeasureTrajectory(scene, xi, data);
  summary.reward = RewardOf(reward, summary.measurement);
  if (check_collision) {
    summary.collision = FirstCollision(scene, xi, options_.substeps, data);
    summary.collision_free = summary.collision.empty();
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

ChompPlanner::Summary ChompPlanner::Plan(const TabletopScene& scene, const ChompReward& reward) const {
  const auto t0 = std::chrono::steady_clock::now();
  TabletopScene::DataPtr data = scene.MakeData();
  Summary best;
  int iterations = 0;
  for (size_t k = 0; k < options_.detours.size(); ++k) {
    Summary s = Optimize(scene, data.get(), reward, InitialTrajectory(scene, options_.detours[k]),
                         options_.iterations, 1.0, 1.0, /*check_collision=*/false);
    s.initial_trajectory = static_cast<int>(k);
    iterations += s.iterations;
    // Collision-free first, then the true reward, then CHOMP's own cost. Once
    // the best so far is collision-free, one that does not beat it on reward
    // and cost cannot be chosen whatever its contacts: it is not checked (the
    // check is about a fifth of a plan).
    const bool beats = s.reward > best.reward + 1e-12 ||
                       (s.reward > best.reward - 1e-12 && s.final_cost < best.final_cost);
    if (best.initial_trajectory >= 0 && best.collision_free && !beats) continue;
    s.collision = FirstCollision(scene, s.trajectory, options_.substeps, data.get());
    s.collision_free = s.collision.empty();
    const bool better = best.initial_trajectory < 0 || (s.collision_free && !best.collision_free) ||
                        (s.collision_free == best.collision_free && beats);
    if (better) best = std::move(s);
  }
  best.iterations = iterations;
  best.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return best;
}

}  // namespace cred
