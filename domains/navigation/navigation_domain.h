#pragma once
// The navigation domain (DESIGN.md §6): a delivery robot on OpenStreetMap
// streets.
//
// Features Φ = [length, distance on each reported terrain], in units of
// Options::length_unit_m (50 m by default), so that the distances on all
// terrains, reported or not, sum to the length. The default terrain set
// reports paved, grass, asphalt and concrete and leaves brick unreported (its
// distance is the remainder), which gives the paper's five features [length,
// paved, grass, asphalt, concrete] without the exact collinearity of the
// length with the terrain distances.
//
// The unit sets how sharply the Boltzmann likelihood σ(β·wᵀΔΦ) separates
// weights (scaling every feature by c is the same as β·c): with 50 m a route
// one street segment longer (60 m median on the default map) is about one
// unit longer, so wᵀΔΦ is O(1) for unit w (median |wᵀΔΦ| between two plans
// on the default map: 1.76). docs/navigation-experiment.md has the older
// measurements behind the default (with the then shortest route, 2281 m, as
// the unit, β = 1 beliefs stayed near r = 0.8).
//
// θ ∈ [0,1]^K: the default shortest path is cut into K consecutive stretches
// of about equal length (each at least one street segment); θ_k gives every
// segment of stretch k (both directions) terrain min(T−1, floor(θ_k·T)). All
// other segments keep their base terrain (terrain.h). The default θ keeps, per
// stretch, the base terrain covering most of its length (the centre of that
// terrain's interval).
//
// Routes — plans and rollouts alike — are simple (no intersection, hence no
// street segment, twice) and at most max_length_factor × the shortest
// start→goal length long, and at most max_detour_m longer than it: routes a
// delivery robot would drive. Plans are the
// exact maximum-reward such route for reward wᵀΦ (simple_route_planner.h).
// Trajectory::states are OSM node ids; Trajectory::path is in metres
// east/north of the map's centre.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/domain.h"
#include "common/memo_cache.h"
#include "domains/navigation/osm_import.h"
#include "domains/navigation/street_graph.h"
#include "domains/navigation/terrain.h"
#include "domains/navigation/simple_route_planner.h"

namespace cred {

// Where a route starts or ends: an OSM node id, or coordinates (snapped to the
// nearest intersection).
struct NodeSpec {
  std::optional<int64_t> osm_id;
  std::optional<LatLon> position;

  static NodeSpec Id(int64_t id) { return {id, std::nullopt}; }
  static NodeSpec At(double lat, double lon) { return {std::nullopt, LatLon{lat, lon}}; }
};

// An environment: θ and the terrain of every street segment it implies.
class NavigationEnvironment : public Environment {
 public:
  NavigationEnvironment(Eigen::VectorXd theta, std::vector<uint8_t> segment_terrain)
      : theta_(std::move(theta)), segment_terrain_(std::move(segment_terrain)) {}
  const Eigen::VectorXd& theta() const override { return theta_; }
  const std::vector<uint8_t>& segment_terrain() const { return segment_terrain_; }

 private:
  Eigen::VectorXd theta_;
  std::vector<uint8_t> segment_terrain_;
};

class NavigationDomain : public Domain {
 public:
  struct Options {
    // The OSM map (ignored by the constructor that takes a StreetGraph).
    std::string map_path = kDefaultMapPath;
    // Unset: the intersection farthest from the mean position of all
    // intersections is the start and the one farthest from the start the
    // goal (straight-line distance, ties to the lowest node id); with only
    // one given, the other is the node farthest from it. Defaults are chosen
    // only among the intersections of the street graph's 2-core (those left
    // after repeatedly removing intersections with one neighbour), so a
    // default start or goal never sits at the end of a dead-end stub that
    // every route must drive first or last.
    std::optional<NodeSpec> start;
    std::optional<NodeSpec> goal;
    TerrainSet terrain_set = DefaultTerrainSet();
    int num_segments = 6;         // K: stretches of the shortest path θ controls
    double length_unit_m = 50.0;  // metres per unit of every feature (> 0)
    uint64_t base_terrain_seed = 1;
    // Routes are at most max_length_factor × the shortest start→goal length
    // L₀ (in [1, 100]) and at most max_detour_m longer than L₀ (in [0, 1e7]),
    // whichever is shorter. The exact route search's time grows
    // exponentially with the slack: 1.2 keeps aguascalientes within its
    // plan-time target, and the detour cap keeps the slack of a long
    // shortest route (a 10,000-intersection city's 17.9 km) from growing
    // with it; on the default map and aguascalientes (L₀ 0.6 and 3.0 km) the
    // factor is the bound (docs/domain-navigation.md has the figures).
    double max_length_factor = 1.2;
    double max_detour_m = 1000.0;
    // Feature ranges (computed on first use, then cached): the default θ plus
    // `range_environments` random θ; in each, plans for `range_weights` random
    // unit w (any signs) and `range_rollouts` random rollouts.
    int range_environments = 8;
    int range_weights = 8;
    int range_rollouts = 8;
    uint64_t range_seed = 7;
  };

  // Loads options.map_path (LoadStreetGraph); throws InvalidArgument on a bad
  // map or options.
  explicit NavigationDomain(const Options& options);
  // Uses `graph` (e.g. MakeSyntheticCity); options.map_path is ignored.
  NavigationDomain(StreetGraph graph, const Options& options);

  std::string name() const override { return "navigation"; }
  const ParameterSpace& parameter_space() const override { return parameter_space_; }
  const std::vector<std::string>& feature_names() const override { return feature_names_; }
  // Every feature is a distance in length_unit_m units ("× 50 m").
  std::vector<std::string> feature_units() const override;
  Eigen::VectorXd default_theta() const override { return default_theta_; }
  std::shared_ptr<const Environment> MakeEnvironment(const Eigen::VectorXd& theta) const override;
  Trajectory Plan(const Environment& env, const Eigen::VectorXd& w) const override;
  // Random routes: from the start, each step uniformly among the edges after
  // which a simple route to the goal within the length bound still exists
  // (SimpleRoutePlanner::Continuations), so every rollout reaches the goal.
  std::vector<Trajectory> RandomRollouts(const Environment& env, int count,
                                         uint64_t seed) const override;
  // The plan for w, with each step replaced with probability epsilon by a
  // uniformly random one of the allowed edges (as in RandomRollouts); after a
  // random step that leaves the plan, the rest is the best completion of the
  // route so far (SimpleRoutePlanner::BestCompletion).
  Trajectory EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w, double epsilon,
                                  uint64_t seed) const override;
  // Per feature, [min, max] over the sampled trajectories (Options:
  // range_*); a range that comes out empty is widened to [lo, lo + 1].
  // Computed on the first call, thread-safely, then cached.
  FeatureRanges feature_ranges() const override;
  // UserStudyWeights(terrain_set()), or empty for a custom terrain set the
  // user study has no weights for.
  Eigen::VectorXd user_study_weights() const override;
  // Streets coloured by terrain, start and goal, trajectories A (blue, solid)
  // and B (magenta, dashed) as arrows, a legend and the map's data credit.
  std::string DrawSvg(const Environment& env,
                      const std::vector<const Trajectory*>& trajectories) const override;

  // The user-study ground truth, normalised: length −1, paved −0.1, grass −2,
  // asphalt −5, concrete −0.1; brick, when reported (not in the paper), −0.1.
  // Throws InvalidArgument for a terrain set with other names.
  static Eigen::VectorXd UserStudyWeights(const TerrainSet& set);

  const StreetGraph& graph() const { return graph_; }
  const TerrainSet& terrain_set() const { return options_.terrain_set; }
  const std::vector<int>& base_terrain() const { return base_terrain_; }
  int start_node() const { return planner_->start(); }
  int goal_node() const { return planner_->goal(); }
  // The longest route allowed, in metres: min(max_length_factor × L₀,
  // L₀ + max_detour_m).
  double max_length_m() const { return planner_->max_length_m(); }
  // L₀, the length of the default start→goal shortest path, in metres.
  double length_scale_m() const { return length_scale_m_; }
  double length_unit_m() const { return options_.length_unit_m; }
  // The default start→goal shortest path (edge indices) and the segment
  // indices of each stretch θ controls.
  const std::vector<int>& default_shortest_path() const { return shortest_path_; }
  const std::vector<std::vector<int>>& theta_stretches() const { return stretches_; }

  // Reward wᵀΦ(edge) of every edge in env (what Plan maximises).
  std::vector<double> EdgeRewards(const Environment& env, const Eigen::VectorXd& w) const;
  // The trajectory of a walk from the start along `edges` in env.
  Trajectory RouteTrajectory(const Environment& env, const std::vector<int>& edges) const;

 private:
  void Initialise();
  const NavigationEnvironment& Cast(const Environment& env) const;
  void CheckWeights(const Eigen::VectorXd& w) const;
  int Resolve(const NodeSpec& spec, const char* which) const;
  Eigen::Vector2d Project(const LatLon& p) const;

  Options options_;
  StreetGraph graph_;
  std::vector<int> base_terrain_;
  std::unique_ptr<SimpleRoutePlanner> planner_;
  double length_scale_m_ = 1.0;
  std::vector<int> shortest_path_;
  std::vector<std::vector<int>> stretches_;
  ParameterSpace parameter_space_;
  std::vector<std::string> feature_names_;
  Eigen::VectorXd default_theta_;
  std::vector<double> edge_length_;      // per edge, metres / length_unit_m
  std::vector<int> edge_segment_;
  std::vector<int> terrain_feature_;     // per terrain: its feature column, or -1 (unreported)
  LatLon projection_origin_;
  std::vector<std::vector<Eigen::Vector2d>> segment_points_;  // projected geometry, metres
  mutable std::once_flag ranges_once_;
  mutable FeatureRanges ranges_;
  // The plan of each (θ, w) that ε-greedy rollouts start from: MBP asks for
  // many rollouts of one mean-belief w, and the exact plan can take far
  // longer than the rollout's own steps.
  MemoCache<std::vector<int>> plans_;
};

}  // namespace cred
