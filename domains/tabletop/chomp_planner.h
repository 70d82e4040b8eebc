#pragma once
// CHOMP with the reward (DESIGN.md §6): covariant functional-gradient
// trajectory optimisation in the SCARA's joint space (Zucker et al., "CHOMP",
// IJRR 2013), its cost augmented by −R̃, a smooth surrogate of the reward wᵀΦ.
//
// A trajectory ξ is N waypoints q_0 … q_{N−1} (rows, 3 joints each) with q_0
// the start and q_{N−1} the goal configuration held fixed. The objective over
// the N − 2 interior waypoints is
//   F(ξ) = α f_prior(ξ) + λ f_obs(ξ) − β R̃(ξ)
//   f_prior = ½ Σ_j ‖q_{j+1} − q_j‖²  (first differences, A = KᵀK tridiagonal)
//   f_obs   = Σ_j Σ_s Σ_o c(d_o(x_s(q_j)) − r_s), CHOMP's hinge-quadratic cost
//             c(d) = −d + ε/2 (d < 0), (ε − d)²/2ε (0 ≤ d < ε), 0 beyond, over
//             the cup's and quill's collision spheres s (radius r_s, centre
//             x_s on the cup's vertical axis) and the obstacle primitives o
//             (the objects' parts and the table top, signed distances d_o);
//             plus the same cost of the cup's distance to each table edge,
//             which keeps the cup over the table
//             (it is the cup's time-weighted sum, without CHOMP's arc-length
//             weighting: waypoints are evenly spaced in time)
//   R̃      = Σ_o w_o · (1/N) Σ_j k_o(cup_j) + w_len · L(cup)/L_ref, with
//             k_o = σ((h_x − |Δx|)/κ) σ((h_y − |Δy|)/κ) a soft indicator of
//             the cup being over object o's footprint rectangle (half sizes h)
// and each iteration is the covariant step ξ ← ξ − (1/η) A⁻¹ ∇F, followed by
// CHOMP's smooth joint-limit correction (a violation v is removed by a
// multiple of A⁻¹v) and a final clip into the limits; a step that raises F
// is rejected and retried with a larger η. Kinematics (cup position and its
// Jacobian) come from MuJoCo (TabletopScene::ArmCupPosition), signed
// distances from the scene's primitives (gradients by central differences).
//
// Gradient descent on F is local, so Plan optimises from several initial
// trajectories (straight in x from start to goal, the cup lifted to a cruise
// height, bending sideways by each of Options::detours in the middle) and
// keeps, among those free of MuJoCo contacts, the one with the highest true
// reward wᵀΦ: Φ's hover fractions are counted by MuJoCo ray casts
// (TabletopScene::ObjectBelowCup), not by the surrogate.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "domains/tabletop/tabletop_scene.h"

namespace cred {

// The reward in terms of per-object hover fractions and the length ratio.
struct ChompReward {
  Eigen::VectorXd object_weights = Eigen::VectorXd::Zero(kTabletopObjects);  // w_o
  double length_weight = 0.0;                                                 // w_len
};

// What a trajectory does, measured with MuJoCo.
struct TabletopMeasurement {
  // Per object, the fraction of the N waypoints at which the ray cast down
  // from the cup's bottom hits it.
  Eigen::VectorXd over = Eigen::VectorXd::Zero(kTabletopObjects);
  // Length of the cup's 3-D polyline / ReferenceLength().
  double length_ratio = 0.0;
  std::vector<Eigen::Vector3d> cup;  // the cup's centre at each waypoint
  static double ReferenceLength();   // |goal − start| of the cup, 1.24 m
};
// data: a workspace of the scene's model to use, or null to make one.
TabletopMeasurement MeasureTrajectory(const TabletopScene& scene, const Eigen::MatrixXd& trajectory,
                                      mjData_* data = nullptr);
double RewardOf(const ChompReward& reward, const TabletopMeasurement& m);

// The first MuJoCo contact of the arm along the trajectory, checked at every
// waypoint and `substeps` − 1 joint-space interpolations between neighbours;
// empty when there is none.
std::string FirstCollision(const TabletopScene& scene, const Eigen::MatrixXd& trajectory, int substeps = 4,
                           mjData_* data = nullptr);

class ChompPlanner {
 public:
  struct Options {
    int waypoints = 32;     // N, including both fixed endpoints
    int iterations = 30;    // per initial trajectory
    // η: the prior alone moves ξ by α/η of the way to its optimum per step.
    double eta = 80.0;
    // α, λ, β. Only their ratios matter (with η). α/β = 10 keeps a reward for
    // length from buying zig-zags (a step's length gain ∝ β, its prior cost ∝ α).
    double smoothness_weight = 10.0;
    double obstacle_weight = 4.0;
    double reward_weight = 1.0;
    double clearance = 0.04;         // ε, metres: the obstacle cost starts this far from a surface
    double kernel_width = 0.015;     // κ, metres: softness of the hover surrogate's footprint edges
    double cruise_height = 0.32;     // the cup centre's height at the middle of the initial trajectories
    // Sideways (y) offsets of the initial trajectories at their middle,
    // metres: straight along row 2, over rows 1 and 3, and around row 0 or
    // beyond row 3.
    std::vector<double> detours = {0.0, -0.24, 0.24, -0.44, 0.40};
    int substeps = 4;  // collision check between waypoints (FirstCollision)
  };

  struct Summary {
    Eigen::MatrixXd trajectory;        // N × 3 joint positions
    TabletopMeasurement measurement;   // hover fractions, length, cup path
    double reward = 0.0;               // the true wᵀΦ of the chosen trajectory
    int initial_trajectory = -1;       // index into Options::detours of the one chosen
    int iterations = 0;                // over all initial trajectories
    double initial_cost = 0.0;         // F of the chosen one's initial trajectory …
    double final_cost = 0.0;           // … and after optimisation
    bool collision_free = false;       // no MuJoCo contact (FirstCollision)
    std::string collision;             // the first contact otherwise
    double seconds = 0.0;
  };

  explicit ChompPlanner(const Options& options);
  const Options& options() const { return options_; }

  // The best trajectory for the reward (see the file comment).
  Summary Plan(const TabletopScene& scene, const ChompReward& reward) const;

  // Optimises from `initial` (N × 3, endpoints the scene's start and goal)
  // for `iterations` steps; with reward_weight and smoothness_weight scaled by
  // the given factors (0 and 0 repair a trajectory: only the obstacle term).
  Summary Optimize(const TabletopScene& scene, const ChompReward& reward, const Eigen::MatrixXd& initial,
                   int iterations, double smoothness_scale = 1.0, double reward_scale = 1.0) const;

  // The initial trajectory bending sideways by `detour` metres.
  Eigen::MatrixXd InitialTrajectory(const TabletopScene& scene, double detour) const;

  // Smooth Gaussian noise for the interior waypoints, A⁻¹ε with ε white
  // (covariance A⁻², as STOMP's: smooth, no jerks), normalised so that the
  // largest standard deviation on joint j is scale[j]; zero at the endpoints.
  Eigen::MatrixXd SmoothNoise(uint64_t seed, const Eigen::Vector3d& scale) const;

  // Clips every waypoint into the joint limits.
  static void ClipToLimits(Eigen::MatrixXd* trajectory);

 private:
  // With check_collision false, collision_free and collision are left unset
  // (Plan checks only the trajectories that can still be chosen).
  Summary Optimize(const TabletopScene& scene, mjData_* data, const ChompReward& reward, const Eigen::MatrixXd& initial,
                   int iterations, double smoothness_scale, double reward_scale, bool check_collision) const;
  // F and its gradient over the interior waypoints (rows 1 … N−2).
  double Cost(const TabletopScene& scene, mjData_* arm_data, const ChompReward& reward, const Eigen::MatrixXd& xi,
              double alpha, double beta, Eigen::MatrixXd* gradient) const;

  Options options_;
  Eigen::MatrixXd a_inverse_;   // (N−2) × (N−2)
  Eigen::MatrixXd noise_factor_;  // A⁻¹ over its largest row norm
};

}  // namespace cred
