#pragma once
// The tabletop domain (DESIGN.md §6, the paper's user-study domain): a SCARA
// arm carries a cup of coffee across a table with seven objects on a 4 × 4
// grid (tabletop_scene.h), planned by CHOMP with the reward (chomp_planner.h).
//
// θ = z ∈ [−3, 3]^20, a latent vector of the layout VAE (layout_vae.h);
// MakeEnvironment decodes it to a layout (DecodeLayout: always valid) and
// builds that layout's MuJoCo model once, shared read-only by every plan in
// the environment. default_theta() is the encoder mean of
// Options::default_layout (checked at construction to decode back to it).
//
// Features Φ (feature_set "groups", the default, as the paper's user study):
//   [fruit, accessories, electronics, length]
// the first three the number of the trajectory's N waypoints (32 by default)
// at which a ray cast straight down from the cup's bottom (MuJoCo mj_ray, the
// arm excluded) hits an object of the group — fruit; accessories = glasses,
// headphones, piggy bank; electronics = laptop, phone, camera — and length the
// cup's 3-D path length in grid cells (0.24 m), so ≥ 5.17 (the straight
// start→goal distance, 1.24 m). These units make the features of two plausible
// trajectories differ by O(1): as fractions and length ratios they differ by
// ~0.1–0.5, the Boltzmann likelihood at β = 1 then treats a noiseless answer
// as nearly a coin flip, and a query carries ~0.02 bits (measured).
// feature_set "objects": one hover count per object in TabletopObject order
// [fruit, laptop, phone, glasses, headphones, camera, piggy_bank, length].
// user_study_weights() = normalise([−0.1, −0.1, −2, −1]) for "groups", empty
// for "objects".
//
// Trajectories: Trajectory::path is the cup's top-down (x, y) at each
// waypoint (metres, world frame of tabletop_scene.h); Trajectory::states holds
// the joint positions, 3 per waypoint in order, as round(q · 10⁶) (µrad for
// the two yaw joints, µm for the quill). reached_goal: the trajectory ends at
// the goal (always: CHOMP keeps its endpoints) and has no MuJoCo contact.
// Random rollouts are random smooth trajectories between the fixed endpoints:
// an initial CHOMP trajectory with a random sideways detour plus smooth
// Gaussian noise (ChompPlanner::SmoothNoise); ε-greedy rollouts are the plan
// for w plus smooth noise scaled by ε. Both are clipped to the joint limits
// and, only if they then collide, pushed out by CHOMP iterations on the
// obstacle term alone.

#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/memo_cache.h"
#include "common/domain.h"
#include "domains/tabletop/chomp_planner.h"
#include "domains/tabletop/layout.h"
#include "domains/tabletop/layout_vae.h"
#include "domains/tabletop/tabletop_scene.h"

namespace cred {

// The user study's object groups: 0 fruit, 1 accessories, 2 electronics.
int TabletopGroupOf(int object);
const std::vector<std::string>& TabletopGroupNames();  // "fruit", "accessories", "electronics"

class TabletopEnvironment : public Environment {
 public:
  TabletopEnvironment(Eigen::VectorXd theta, std::shared_ptr<const TabletopScene> scene)
      : theta_(std::move(theta)), scene_(std::move(scene)) {}
  const Eigen::VectorXd& theta() const override { return theta_; }
  const TabletopScene& scene() const { return *scene_; }
  const TabletopLayout& layout() const { return scene_->layout(); }

 private:
  Eigen::VectorXd theta_;
  std::shared_ptr<const TabletopScene> scene_;
};

class TabletopDomain : public Domain {
 public:
  struct Options {
    std::string vae_path = DefaultLayoutVaePath();
    std::string feature_set = "groups";  // "groups" or "objects"
    ChompPlanner::Options planner;
    // The layout of default_theta(): fruit (1,2), laptop (2,1), phone (2,3),
    // glasses (3,0), headphones (0,2), camera (1,0), piggy bank (3,2) as
    // (row, col) — two electronics on the start→goal line (row 2).
    TabletopLayout default_layout = {{6, 9, 11, 12, 2, 4, 14}};
    // Noise of random rollouts per joint (shoulder, elbow rad; quill m), the
    // largest standard deviation over the waypoints …
    Eigen::Vector3d random_noise = Eigen::Vector3d(0.25, 0.25, 0.06);
    // … and of ε-greedy rollouts at ε = 1 (scaled by ε).
    Eigen::Vector3d epsilon_noise = Eigen::Vector3d(0.25, 0.25, 0.06);
    int repair_iterations = 15;  // obstacle-only CHOMP steps for a colliding rollout
    // Feature ranges (computed on first use, then cached): in the default
    // environment and range_environments − 1 seeded random θ, the plans for
    // ±each unit feature direction (and the user-study w) and range_rollouts
    // random rollouts.
    int range_environments = 3;
    int range_rollouts = 6;
  };

  explicit TabletopDomain(const Options& options);

  std::string name() const override { return "tabletop"; }
  const ParameterSpace& parameter_space() const override { return parameter_space_; }
  const std::vector<std::string>& feature_names() const override { return feature_names_; }
  // Hover counts are waypoints over the object(s); length is in grid cells.
  std::vector<std::string> feature_units() const override;
  // The MuJoCo scene rendered offscreen (tabletop_picture.h) with the cup
  // paths; "" where EGL is not usable.
  std::string DrawPicturePng(const Environment& env,
                             const std::vector<const Trajectory*>& trajectories) const override;
  Eigen::VectorXd default_theta() const override { return default_theta_; }
  std::shared_ptr<const Environment> MakeEnvironment(const Eigen::VectorXd& theta) const override;
  Trajectory Plan(const Environment& env, const Eigen::VectorXd& w) const override;
  std::vector<Trajectory> RandomRollouts(const Environment& env, int count, uint64_t seed) const override;
  Trajectory EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w, double epsilon,
                                  uint64_t seed) const override;
  FeatureRanges feature_ranges() const override;
  Eigen::VectorXd user_study_weights() const override;
  // Top-down picture (DrawTabletopSvg): table, grid, objects by group,
  // robot, trajectories A and B.
  std::string DrawSvg(const Environment& env, const std::vector<const Trajectory*>& trajectories) const override;

  const Options& options() const { return options_; }
  const LayoutVae& vae() const { return vae_; }
  const ChompPlanner& planner() const { return planner_; }
  // The layout and the MuJoCo scene of an environment this domain made.
  TabletopLayout LayoutOf(const Environment& env) const;
  const TabletopScene& SceneOf(const Environment& env) const;
  // Φ of a measured trajectory, as described above.
  Eigen::VectorXd Features(const TabletopMeasurement& measurement) const;
  // The CHOMP reward for w (feature_dim() finite entries).
  ChompReward RewardFor(const Eigen::VectorXd& w) const;

 private:
  const TabletopEnvironment& Cast(const Environment& env) const;
  Trajectory ToTrajectory(const Eigen::MatrixXd& joints, const TabletopMeasurement& measurement,
                          const std::string& collision) const;
  // Clips, and if it collides, repairs; then measures.
  Trajectory Finish(const TabletopScene& scene, Eigen::MatrixXd joints, const char* what) const;

  Options options_;
  bool per_object_ = false;
  LayoutVae vae_;
  ChompPlanner planner_;
  ParameterSpace parameter_space_;
  std::vector<std::string> feature_names_;
  Eigen::VectorXd default_theta_;
  mutable std::once_flag ranges_once_;
  mutable FeatureRanges ranges_;
  // (θ, w) → the CHOMP plan ε-greedy rollouts add their noise to (planned
  // once; MBP asks for hundreds of rollouts of one w per round).
  MemoCache<std::shared_ptr<const ChompPlanner::Summary>> plans_;
};

}  // namespace cred
