#include "domains/navigation/navigation_domain.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "common/check.h"
#include "domains/navigation/map_svg.h"
#include "common/splitmix.h"

namespace cred {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kMetersPerDegree = 6371008.8 * kPi / 180.0;

// Index of the candidate farthest (straight line) from p; ties to the lowest
// index, which is the lowest id since nodes are sorted.
int Farthest(const StreetGraph& graph, const std::vector<int>& candidates, const LatLon& p) {
  int best = candidates.front();
  double best_d = -1.0;
  for (int i : candidates) {
    const double d = HaversineMeters(p, graph.nodes[i].position);
    if (d > best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

// The nodes of the undirected street graph's 2-core, in index order: what is
// left after repeatedly removing nodes with at most one distinct neighbour,
// i.e. every node not on a dead-end chain. All nodes when fewer than two are
// left (a map that is a tree has only dead ends).
std::vector<int> TwoCore(const StreetGraph& graph) {
  const int n = graph.num_nodes();
  std::vector<std::vector<int>> neighbours(n);
  for (const StreetEdge& e : graph.edges) {
    neighbours[e.from].push_back(e.to);
    neighbours[e.to].push_back(e.from);
  }
  std::vector<int> degree(n), peel;
  for (int v = 0; v < n; ++v) {
    std::sort(neighbours[v].begin(), neighbours[v].end());
    neighbours[v].erase(std::unique(neighbours[v].begin(), neighbours[v].end()), neighbours[v].end());
    degree[v] = static_cast<int>(neighbours[v].size());
    if (degree[v] <= 1) peel.push_back(v);
  }
  std::vector<char> removed(n, 0);
  while (!peel.empty()) {
    const int v = peel.back();
    peel.pop_back();
    if (removed[v]) continue;
    removed[v] = 1;
    for (int u : neighbours[v])
      if (!removed[u] && --degree[u] <= 1) peel.push_back(u);
  }
  std::vector<int> core;
  for (int v = 0; v < n; ++v)
    if (!removed[v]) core.push_back(v);
  if (core.size() < 2) {
    core.resize(n);
    for (int v = 0; v < n; ++v) core[v] = v;
  }
  return core;
}
// The user study's weight of a terrain (length is −1), NaN when it has none.
double StudyWeight(const std::string& terrain) {
  if (terrain == "paved" || terrain == "concrete" || terrain == "brick") return -0.1;
  if (terrain == "grass") return -2.0;
  if (terrain == "asphalt") return -5.0;
  return std::nan("");
}

}  // namespace

NavigationDomain::NavigationDomain(const Options& options)
    : options_(options), graph_(LoadStreetGraph(options.map_path)) {
  Initialise();
}

NavigationDomain::NavigationDomain(StreetGraph graph, const Options& options)
    : options_(options), graph_(std::move(graph)) {
  Initialise();
}

void NavigationDomain::Initialise() {
  CheckStreetGraph(graph_);
  const TerrainSet& terrains = options_.terrain_set;
  CheckTerrainSet(terrains);
  CRED_CHECK_ARG(terrains.size() <= 255, "terrain set '" << terrains.name << "' has more than 255 types");
  const int k_stretches = options_.num_segments;
  CRED_CHECK_ARG(k_stretches >= 1 && k_stretches <= 1000,
                 "num_segments = " << k_stretches << " is outside [1, 1000]");
  CRED_CHECK_ARG(std::isfinite(options_.length_unit_m) && options_.length_unit_m > 0.0,
                 "length_unit_m = " << options_.length_unit_m << " must be finite and > 0");
  CRED_CHECK_ARG(std::isfinite(options_.max_length_factor) && options_.max_length_factor >= 1.0 &&
                     options_.max_length_factor <= 100.0,
                 "max_length_factor = " << options_.max_length_factor << " is outside [1, 100]");
  CRED_CHECK_ARG(std::isfinite(options_.max_detour_m) && options_.max_detour_m >= 0.0 &&
                     options_.max_detour_m <= 1e7,
                 "max_detour_m = " << options_.max_detour_m << " is outside [0, 1e7]");
  CRED_CHECK_ARG(options_.range_environments >= 0 && options_.range_weights >= 0 &&
                     options_.range_rollouts >= 0,
                 "feature-range sample counts must be >= 0");
  base_terrain_ = AssignBaseTerrain(graph_, terrains, options_.base_terrain_seed);

  // Start and goal.
  LatLon centre;
  for (const StreetNode& n : graph_.nodes) {
    centre.lat += n.position.lat / graph_.num_nodes();
    centre.lon += n.position.lon / graph_.num_nodes();
  }
  int start = options_.start ? Resolve(*options_.start, "start") : -1;
  int goal = options_.goal ? Resolve(*options_.goal, "goal") : -1;
  if (start < 0 || goal < 0) {
    const std::vector<int> core = TwoCore(graph_);
    if (start < 0 && goal < 0) start = Farthest(graph_, core, centre);
    if (goal < 0) goal = Farthest(graph_, core, graph_.nodes[start].position);
    if (start < 0) start = Farthest(graph_, core, graph_.nodes[goal].position);
  }
  CRED_CHECK_ARG(start != goal, "start and goal are the same intersection (node "
                                    << graph_.nodes[start].id << ")");

  // The default shortest path fixes the length scale and θ's stretches.
  std::vector<double> edge_meters(graph_.num_edges());
  for (int e = 0; e < graph_.num_edges(); ++e)
    edge_meters[e] = graph_.segments[graph_.edges[e].segment].length_m;
  shortest_path_ = ShortestPathEdges(graph_, edge_meters, start, goal, &length_scale_m_);
  CRED_CHECK_ARG(length_scale_m_ > 0.0, "the start→goal shortest path has length 0");
  const int hops = static_cast<int>(shortest_path_.size());
  CRED_CHECK_ARG(hops >= k_stretches, "the start→goal shortest path has " << hops
                                          << " street segments, fewer than num_segments = " << k_stretches
                                          << "; lower num_segments or choose a farther goal");
  // Stretch k starts at the first hop whose midpoint lies past k/K of the
  // length, kept strictly increasing so that no stretch is empty.
  std::vector<int> begin(k_stretches + 1, 0);
  begin[k_stretches] = hops;
  {
    std::vector<double> mid(hops);
    double walked = 0.0;
    for (int i = 0; i < hops; ++i) {
      mid[i] = walked + edge_meters[shortest_path_[i]] / 2.0;
      walked += edge_meters[shortest_path_[i]];
    }
    for (int k = 1; k < k_stretches; ++k) {
      int b = static_cast<int>(std::lower_bound(mid.begin(), mid.end(), length_scale_m_ * k / k_stretches) -
                               mid.begin());
      begin[k] = std::clamp(b, begin[k - 1] + 1, hops - (k_stretches - k));
    }
  }
  stretches_.assign(k_stretches, {});
  default_theta_.resize(k_stretches);
  parameter_space_.lower = Eigen::VectorXd::Zero(k_stretches);
  parameter_space_.upper = Eigen::VectorXd::Ones(k_stretches);
  std::ostringstream intervals;
  for (int t = 0; t < terrains.size(); ++t)
    intervals << (t ? ", " : "") << "[" << static_cast<double>(t) / terrains.size() << ", "
              << static_cast<double>(t + 1) / terrains.size() << (t + 1 == terrains.size() ? "] " : ") ")
              << terrains.types[t].name;
  for (int k = 0; k < k_stretches; ++k) {
    std::vector<double> by_terrain(terrains.size(), 0.0);
    double meters = 0.0;
    for (int i = begin[k]; i < begin[k + 1]; ++i) {
      const int segment = graph_.edges[shortest_path_[i]].segment;
      stretches_[k].push_back(segment);
      by_terrain[base_terrain_[segment]] += edge_meters[shortest_path_[i]];
      meters += edge_meters[shortest_path_[i]];
    }
    const int dominant =
        static_cast<int>(std::max_element(by_terrain.begin(), by_terrain.end()) - by_terrain.begin());
    default_theta_[k] = terrains.ThetaOf(dominant);
    std::ostringstream name, description;
    name << "stretch_" << k + 1 << "_terrain";
    description << "terrain of stretch " << k + 1 << " of " << k_stretches
                << " of the default start->goal shortest path (street segments " << begin[k] + 1 << "-"
                << begin[k + 1] << " of " << hops << ", from node "
                << graph_.nodes[graph_.edges[shortest_path_[begin[k]]].from].id << " to node "
                << graph_.nodes[graph_.edges[shortest_path_[begin[k + 1] - 1]].to].id << ", "
                << std::lround(meters) << " m): " << intervals.str();
    parameter_space_.names.push_back(name.str());
    parameter_space_.descriptions.push_back(description.str());
  }

  planner_ = std::make_unique<SimpleRoutePlanner>(
      graph_, start, goal,
      std::min(options_.max_length_factor * length_scale_m_, length_scale_m_ + options_.max_detour_m));

  feature_names_ = {"length"};
  terrain_feature_.assign(terrains.size(), -1);
  for (int t = 0; t < terrains.size(); ++t) {
    if (!terrains.types[t].reported) continue;
    terrain_feature_[t] = static_cast<int>(feature_names_.size());
    feature_names_.push_back(terrains.types[t].name);
  }
  edge_length_.resize(graph_.num_edges());
  edge_segment_.resize(graph_.num_edges());
  for (int e = 0; e < graph_.num_edges(); ++e) {
    edge_length_[e] = edge_meters[e] / options_.length_unit_m;
    edge_segment_[e] = graph_.edges[e].segment;
  }

  double lat_lo = 90, lat_hi = -90, lon_lo = 180, lon_hi = -180;
  for (const StreetNode& n : graph_.nodes) {
    lat_lo = std::min(lat_lo, n.position.lat);
    lat_hi = std::max(lat_hi, n.position.lat);
    lon_lo = std::min(lon_lo, n.position.lon);
    lon_hi = std::max(lon_hi, n.position.lon);
  }
  projection_origin_ = {(lat_lo + lat_hi) / 2, (lon_lo + lon_hi) / 2};
  for (const StreetSegment& s : graph_.segments) {
    std::vector<Eigen::Vector2d> points;
    for (const LatLon& p : s.geometry) points.push_back(Project(p));
    segment_points_.push_back(std::move(points));
  }
}

int NavigationDomain::Resolve(const NodeSpec& spec, const char* which) const {
  CRED_CHECK_ARG(spec.osm_id.has_value() != spec.position.has_value(),
                 "the " << which << " needs exactly one of an OSM node id or coordinates");
  if (spec.osm_id) {
    const int node = graph_.FindNode(*spec.osm_id);
    CRED_CHECK_ARG(node >= 0, "the " << which << " node " << *spec.osm_id
                                     << " is not an intersection of the street network of '"
                                     << graph_.source << "'");
    return node;
  }
  return graph_.NearestNode(*spec.position);
}

Eigen::Vector2d NavigationDomain::Project(const LatLon& p) const {
  // Equirectangular around the map centre: metres, y north. Accurate to well
  // under a percent over a city.
  return {(p.lon - projection_origin_.lon) * std::cos(projection_origin_.lat * kPi / 180.0) *
              kMetersPerDegree,
          (p.lat - projection_origin_.lat) * kMetersPerDegree};
}

const NavigationEnvironment& NavigationDomain::Cast(const Environment& env) const {
  const auto* nav = dynamic_cast<const NavigationEnvironment*>(&env);
  CRED_CHECK_ARG(nav != nullptr, "the environment was not made by a navigation domain");
  CRED_CHECK_ARG(nav->segment_terrain().size() == graph_.segments.size(),
                 "the environment has " << nav->segment_terrain().size() << " segments, the map "
                                        << graph_.segments.size() << ": made by another domain");
  return *nav;
}

void NavigationDomain::CheckWeights(const Eigen::VectorXd& w) const {
  CRED_CHECK_ARG(w.size() == feature_dim(),
                 "w has " << w.size() << " entries, the navigation features " << feature_dim());
  CRED_CHECK_ARG(w.allFinite(), "w has a non-finite entry");
}

std::shared_ptr<const Environment> NavigationDomain::MakeEnvironment(const Eigen::VectorXd& theta) const {
  CRED_CHECK_ARG(theta.size() == parameter_space_.dim(),
                 "theta has " << theta.size() << " entries, expected " << parameter_space_.dim());
  CRED_CHECK_ARG(parameter_space_.Contains(theta),
                 "theta = [" << theta.transpose() << "] is not finite or not inside [0, 1]^" << theta.size());
  std::vector<uint8_t> terrain(base_terrain_.begin(), base_terrain_.end());
  for (int k = 0; k < theta.size(); ++k) {
    const int t = options_.terrain_set.FromTheta(theta[k]);
    for (int segment : stretches_[k]) terrain[segment] = static_cast<uint8_t>(t);
  }
  return std::make_shared<NavigationEnvironment>(theta, std::move(terrain));
}

std::vector<double> NavigationDomain::EdgeRewards(const Environment& env, const Eigen::VectorXd& w) const {
  CheckWeights(w);
  const std::vector<uint8_t>& terrain = Cast(env).segment_terrain();
  std::vector<double> reward(edge_length_.size());
  for (size_t e = 0; e < reward.size(); ++e) {
    const int f = terrain_feature_[terrain[edge_segment_[e]]];
    reward[e] = edge_length_[e] * (w[0] + (f >= 0 ? w[f] : 0.0));
  }
  return reward;
}

Trajectory NavigationDomain::RouteTrajectory(const Environment& env, const std::vector<int>& edges) const {
  const std::vector<uint8_t>& terrain = Cast(env).segment_terrain();
  Trajectory t;
  t.features = Eigen::VectorXd::Zero(feature_dim());
  int node = start_node();
  t.states.push_back(graph_.nodes[node].id);
  t.path.push_back(Project(graph_.nodes[node].position));
  for (int e : edges) {
    CRED_CHECK_ARG(e >= 0 && e < graph_.num_edges() && graph_.edges[e].from == node,
                   "edge " << e << " does not continue the walk at node " << graph_.nodes[node].id);
    const StreetEdge& edge = graph_.edges[e];
    t.features[0] += edge_length_[e];
    if (const int f = terrain_feature_[terrain[edge.segment]]; f >= 0) t.features[f] += edge_length_[e];
    const std::vector<Eigen::Vector2d>& points = segment_points_[edge.segment];
    if (edge.reversed) {
      t.path.insert(t.path.end(), points.rbegin() + 1, points.rend());
    } else {
      t.path.insert(t.path.end(), points.begin() + 1, points.end());
    }
    node = edge.to;
    t.states.push_back(graph_.nodes[node].id);
  }
  t.reached_goal = node == goal_node();
  if (!t.reached_goal) {
    std::ostringstream note;
    note << "the walk ends at node " << graph_.nodes[node].id << " after " << edges.size()
         << " street segments, not at the goal";
    t.note = note.str();
  }
  return t;
}

Trajectory NavigationDomain::Plan(const Environment& env, const Eigen::VectorXd& w) const {
  return RouteTrajectory(env, planner_->Best(EdgeRewards(env, w)).edges);
}

std::vector<Trajectory> NavigationDomain::RandomRollouts(const Environment& env, int count,
                                                         uint64_t seed) const {
  CRED_CHECK_ARG(count >= 0 && count <= 1000000, "count = " << count << " is outside [0, 1000000]");
  Cast(env);
  std::vector<Trajectory> rollouts;
  rollouts.reserve(count);
  for (int k = 0; k < count; ++k) {
    SplitMix64 rng(StreamSeed(seed, static_cast<uint64_t>(k)));
    std::vector<int> edges;
    for (std::vector<int> next = planner_->Continuations(edges); !next.empty();
         next = planner_->Continuations(edges))
      edges.push_back(next[rng.Below(static_cast<int>(next.size()))]);
    rollouts.push_back(RouteTrajectory(env, edges));
  }
  return rollouts;
}

Trajectory NavigationDomain::EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w,
                                                  double epsilon, uint64_t seed) const {
  CRED_CHECK_ARG(std::isfinite(epsilon) && epsilon >= 0.0 && epsilon <= 1.0,
                 "epsilon = " << epsilon << " is outside [0, 1]");
  const std::vector<double> rewards = EdgeRewards(env, w);
  // The route the greedy steps follow: the plan, and after each random step
  // off it the best completion of the route so far.
  std::vector<double> key(env.theta().data(), env.theta().data() + env.theta().size());
  key.insert(key.end(), w.data(), w.data() + w.size());
  std::vector<int> plan = plans_.GetOrCompute(key, [&] { return planner_->Best(rewards).edges; });
  SplitMix64 rng(StreamSeed(seed, 0));
  std::vector<int> edges;
  while (edges.size() < plan.size()) {
    int e = plan[edges.size()];
    if (rng.Uniform() < epsilon) {
      const std::vector<int> next = planner_->Continuations(edges);
      e = next[rng.Below(static_cast<int>(next.size()))];
    }
    edges.push_back(e);
    if (e != plan[edges.size() - 1]) plan = planner_->BestCompletion(rewards, edges).edges;
  }
  return RouteTrajectory(env, edges);
}

FeatureRanges NavigationDomain::feature_ranges() const {
  std::call_once(ranges_once_, [this] {
    SplitMix64 rng(options_.range_seed);
    const int d = feature_dim();
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(d, std::numeric_limits<double>::infinity());
    Eigen::VectorXd hi = -lo;
    for (int i = 0; i <= options_.range_environments; ++i) {
      Eigen::VectorXd theta = default_theta_;
      if (i > 0)
        for (int k = 0; k < theta.size(); ++k) theta[k] = rng.Uniform();
      const auto env = MakeEnvironment(theta);
      std::vector<Trajectory> samples = RandomRollouts(*env, options_.range_rollouts, rng.Next());
      for (int j = 0; j < options_.range_weights; ++j) {
        Eigen::VectorXd w(d);
        for (int c = 0; c < d; ++c) w[c] = rng.Normal();
        samples.push_back(Plan(*env, w / std::max(w.norm(), 1e-12)));
      }
      for (const Trajectory& t : samples) {
        lo = lo.cwiseMin(t.features);
        hi = hi.cwiseMax(t.features);
      }
    }
    for (int c = 0; c < d; ++c) {
      if (!(lo[c] <= hi[c])) lo[c] = hi[c] = 0.0;  // no samples at all
      if (hi[c] - lo[c] < 1e-9) hi[c] = lo[c] + 1.0;
    }
    ranges_ = {lo, hi};
  });
  return ranges_;
}

std::string NavigationDomain::DrawSvg(const Environment& env,
                                      const std::vector<const Trajectory*>& trajectories) const {
  const std::vector<uint8_t>& terrain = Cast(env).segment_terrain();
  const TerrainSet& terrains = options_.terrain_set;
  MapPicture picture;
  picture.title = "cred navigation: " + graph_.source;
  for (size_t i = 0; i < graph_.segments.size(); ++i)
    picture.streets.push_back({segment_points_[i], terrains.types[terrain[i]].colour});
  for (const TerrainType& t : terrains.types) picture.legend.push_back({t.name, t.colour});
  picture.start = Project(graph_.nodes[start_node()].position);
  picture.goal = Project(graph_.nodes[goal_node()].position);
  picture.trajectories = trajectories;
  picture.credit = graph_.attribution;
  return RenderMapSvg(picture);
}

std::vector<std::string> NavigationDomain::feature_units() const {
  std::ostringstream unit;
  unit << "\u00d7 " << options_.length_unit_m << " m";
  return std::vector<std::string>(feature_names_.size(), unit.str());
}

Eigen::VectorXd NavigationDomain::user_study_weights() const {
  for (const TerrainType& t : options_.terrain_set.types)
    if (t.reported && std::isnan(StudyWeight(t.name))) return {};
  return UserStudyWeights(options_.terrain_set);
}

Eigen::VectorXd NavigationDomain::UserStudyWeights(const TerrainSet& set) {
  std::vector<double> w = {-1.0};
  for (const TerrainType& t : set.types) {
    if (!t.reported) continue;  // its cost is the length weight's alone
    w.push_back(StudyWeight(t.name));
    CRED_CHECK_ARG(!std::isnan(w.back()), "the user study has no weight for terrain '" << t.name << "'");
  }
  return Eigen::Map<const Eigen::VectorXd>(w.data(), static_cast<Eigen::Index>(w.size())).normalized();
}

}  // namespace cred
