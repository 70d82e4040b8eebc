// cred-draw: writes an SVG of a navigation map with up to two planned
// trajectories (A and B), e.g.
//   cred-draw --user-study --wb=-1,0,0,0,0 --theta 0.6,0.6,0.6,0.6,0.6,0.6 -o map.svg

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "tools/vector_text.h"
#include "domains/navigation/navigation_domain.h"
#include "domains/navigation/synthetic_city.h"

namespace {

using cred::NodeSpec;

// "ID" or "LAT,LON".
NodeSpec ParseNode(const std::string& text, const char* flag) {
  std::istringstream in(text);
  if (text.find(',') != std::string::npos) {
    double lat = 0, lon = 0;
    char comma = 0;
    in >> lat >> comma >> lon;
    CRED_CHECK_ARG(in && comma == ',' && (in >> std::ws).eof(),
                   flag << " '" << text << "' is neither an OSM node id nor LAT,LON");
    return NodeSpec::At(lat, lon);
  }
  int64_t id = 0;
  in >> id;
  CRED_CHECK_ARG(in && (in >> std::ws).eof(), flag << " '" << text << "' is neither an OSM node id nor LAT,LON");
  return NodeSpec::Id(id);
}

using cred::tools::Format;
using cred::tools::ToVector;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Draws a navigation map (streets coloured by terrain, start and goal) with up to two\n"
      "value-iteration trajectories A and B as arrows, and writes it as SVG.\n"
      "Weight vectors and theta are comma-separated; features are [length, <terrains>]."};
  std::string map = cred::kDefaultMapPath;
  int synthetic = 0;
  uint64_t city_seed = 1;
  std::string start, goal, terrain_set = "default", output;
  uint64_t terrain_seed = 1;
  int segments = 6, horizon = 0;
  double gamma = 1.0;
  std::vector<double> theta, wa, wb;
  bool user_study = false;

  auto* map_option = app.add_option("--map", map, "OSM map (.osm, .osm.bz2, .osm.gz, .osm.pbf)")
                         ->capture_default_str();
  app.add_option("--synthetic", synthetic, "use a synthetic N x N-block grid city instead of a map")
      ->check(CLI::Range(1, 2000))
      ->excludes(map_option);
  app.add_option("--city-seed", city_seed, "seed of the synthetic city")->capture_default_str();
  app.add_option("--start", start, "start: OSM node id or LAT,LON (nearest intersection); default: "
                                   "the intersection farthest from the mean "
                                   "position of all intersections");
  app.add_option("--goal", goal, "goal: OSM node id or LAT,LON; default: the intersection farthest "
                                 "from the start");
  app.add_option("--terrain-set", terrain_set, "terrain set: default (features paved, grass, asphalt, "
                                               "concrete; brick on the map, implied by the length) "
                                               "or full (brick a feature too)")
      ->check(CLI::IsMember({"default", "full"}))
      ->capture_default_str();
  app.add_option("--terrain-seed", terrain_seed, "seed of the base terrain of untagged streets")
      ->capture_default_str();
  app.add_option("--segments", segments, "stretches of the start->goal shortest path theta controls")
      ->capture_default_str();
  app.add_option("--theta", theta, "environment theta in [0,1]^segments; default: the domain's default theta")
      ->delimiter(',');
  app.add_option("--horizon", horizon, "most steps a route may take; 0: twice the shortest path's hops")
      ->capture_default_str();
  app.add_option("--gamma", gamma, "discount in (0, 1]")->capture_default_str();
  auto* wa_option = app.add_option("--wa", wa, "weights of trajectory A")->delimiter(',');
  app.add_flag("--user-study", user_study,
               "trajectory A uses the user-study ground truth w ~ [-1, -0.1, -2, -5, -0.1]")
      ->excludes(wa_option);
  app.add_option("--wb", wb, "weights of trajectory B (needs A: --wa or --user-study)")->delimiter(',');
  app.add_option("-o,--output", output, "SVG file to write")->required();
  CLI11_PARSE(app, argc, argv);

  try {
    CRED_CHECK_ARG(wb.empty() || !wa.empty() || user_study, "--wb needs trajectory A: give --wa or --user-study");
    cred::NavigationDomain::Options options;
    options.map_path = map;
    if (!start.empty()) options.start = ParseNode(start, "--start");
    if (!goal.empty()) options.goal = ParseNode(goal, "--goal");
    options.terrain_set = cred::TerrainSetByName(terrain_set);
    options.base_terrain_seed = terrain_seed;
    options.num_segments = segments;
    options.horizon = horizon;
    options.gamma = gamma;
    std::optional<cred::NavigationDomain> domain;
    if (synthetic > 0) {
      cred::SyntheticCityOptions city;
      city.blocks = synthetic;
      city.seed = city_seed;
      domain.emplace(cred::MakeSyntheticCity(city), options);
    } else {
      domain.emplace(options);
    }
    const Eigen::VectorXd env_theta = theta.empty() ? domain->default_theta() : ToVector(theta);
    const auto env = domain->MakeEnvironment(env_theta);

    std::vector<Eigen::VectorXd> weights;
    if (user_study) {
      weights.push_back(cred::NavigationDomain::UserStudyWeights(domain->terrain_set()));
    } else if (!wa.empty()) {
      weights.push_back(ToVector(wa));
    }
    if (!wb.empty()) weights.push_back(ToVector(wb));
    std::vector<cred::Trajectory> trajectories;
    for (const Eigen::VectorXd& w : weights) trajectories.push_back(domain->Plan(*env, w));
    std::vector<const cred::Trajectory*> drawn;
    for (const cred::Trajectory& t : trajectories) drawn.push_back(&t);
    const std::string svg = domain->DrawSvg(*env, drawn);

    std::ofstream out(output, std::ios::binary);
    out << svg;
    out.close();
    CRED_CHECK_ARG(out.good(), "cannot write '" << output << "'");

    const cred::StreetGraph& g = domain->graph();
    std::cout << "map: " << g.source << " (" << g.num_nodes() << " intersections, " << g.segments.size()
              << " street segments)\n"
              << "start " << g.nodes[domain->start_node()].id << ", goal " << g.nodes[domain->goal_node()].id
              << ", horizon " << domain->horizon() << ", theta " << Format(env_theta) << "\n";
    std::string names;
    for (const std::string& n : domain->feature_names()) names += (names.empty() ? "" : ",") + n;
    for (size_t i = 0; i < trajectories.size(); ++i) {
      const cred::Trajectory& t = trajectories[i];
      std::cout << (i == 0 ? "A" : "B") << ": w " << Format(weights[i]) << " -> features [" << names
                << "] = " << Format(t.features) << ", " << t.states.size() - 1 << " segments"
                << (t.reached_goal ? "" : " (did not reach the goal: " + t.note + ")") << "\n";
    }
    std::cout << "wrote " << output << "\n";
  } catch (const cred::InvalidArgument& e) {
    std::cerr << "cred-draw: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
