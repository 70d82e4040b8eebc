// cred-draw: writes an SVG of a navigation map with up to two planned
// trajectories (A and B), e.g.
//   cred-draw --user-study --wb=-1,0,0,0,0 --theta 0.6,0.6,0.6,0.6,0.6,0.6 -o map.svg
// or, for any domain, round K of a recorded session as its participant saw
// it (A's and B's pictures side by side, as on the web collector's page):
//   cred-draw --db cred-session.db --session ID --round K -o round.svg

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "common/parse_flags.h"
#include "common/session_config.h"
#include "common/session_store.h"
#include "domains/registry.h"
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

// The value of attribute `name` of the first <svg> element of `svg`.
double SvgSize(const std::string& svg, const std::string& name) {
  const size_t tag = svg.find("<svg");
  const size_t at = svg.find(" " + name + "=\"", tag);
  CRED_CHECK_ARG(tag != std::string::npos && at != std::string::npos,
                 "a domain drawing has no <svg " << name << "=...>");
  return std::stod(svg.substr(at + name.size() + 3));
}

// Two drawings side by side under the headings A and B, as the page shows them.
std::string SideBySide(const std::string& a, const std::string& b, const std::string& title) {
  const auto body = [](const std::string& svg) { return svg.substr(svg.find("<svg")); };
  const double wa = SvgSize(a, "width"), wb = SvgSize(b, "width");
  const double height = std::max(SvgSize(a, "height"), SvgSize(b, "height")) + 40;
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\""
      << wa + wb + 20 << "\" height=\"" << height << "\" font-family=\"sans-serif\">\n<title>" << title
      << "</title>\n<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n"
      << "<text x=\"" << wa / 2 << "\" y=\"28\" text-anchor=\"middle\" font-size=\"24\" "
      << "font-weight=\"bold\">A</text>\n<text x=\"" << wa + 20 + wb / 2
      << "\" y=\"28\" text-anchor=\"middle\" font-size=\"24\" font-weight=\"bold\">B</text>\n"
      << "<g transform=\"translate(0,40)\">" << body(a) << "</g>\n"
      << "<g transform=\"translate(" << wa + 20 << ",40)\">" << body(b) << "</g>\n</svg>\n";
  return out.str();
}

// Round `round` of `session` in `db`, drawn by the session's own domain.
std::string DrawRecordedRound(const std::string& db, const std::string& session, int round) {
  const cred::SessionStore store = cred::SessionStore::Open(db);
  const auto record = store.LoadSession(session);
  CRED_CHECK_ARG(record.has_value(), db << " holds no session '" << session
                                        << "' (cred-replay --db " << db << " --list lists them)");
  const auto r = store.LoadRound(session, round);
  CRED_CHECK_ARG(r.has_value(), "session '" << session << "' in " << db << " has no round " << round);
  const cred::SessionConfig config = cred::SessionConfig::FromJson(nlohmann::json::parse(record->config_json));
  const std::unique_ptr<cred::Domain> domain = cred::MakeDomain(config.domain);
  const auto env = domain->MakeEnvironment(r->theta);
  return SideBySide(domain->DrawSvg(*env, {&r->a}), domain->DrawSvg(*env, {nullptr, &r->b}),
                    "session " + session + ", round " + std::to_string(round));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Draws a navigation map (streets coloured by terrain, start and goal) with up to two\n"
      "planned trajectories A and B as arrows, and writes it as SVG.\n"
      "Weight vectors and theta are comma-separated; features are [length, <terrains>].\n"
      "With --db, --session and --round: round K of a recorded session of any domain, A and B "
      "side by side as its participant saw them."};
  std::string map = cred::kDefaultMapPath;
  int synthetic = 0;
  uint64_t city_seed = 1;
  std::string start, goal, terrain_set = "default", output;
  uint64_t terrain_seed = 1;
  int segments = 6;
  double max_length_factor = cred::NavigationDomain::Options{}.max_length_factor;
  double max_detour_m = cred::NavigationDomain::Options{}.max_detour_m;
  std::vector<double> theta, wa, wb;
  bool user_study = false;

  std::string db, session;
  int round = 0;
  auto* db_option =
      app.add_option("--db", db, "draw a recorded round instead (any domain): the session database");
  app.add_option("--session", session, "with --db: the session id")->needs(db_option);
  app.add_option("--round", round, "with --db: the round, from 1")->needs(db_option)->check(
      CLI::PositiveNumber);
  auto* map_option = app.add_option("--map", map, "OSM map (.osm, .osm.bz2, .osm.gz, .osm.pbf)")
                         ->capture_default_str();
  app.add_option("--synthetic", synthetic, "use a synthetic N x N-block grid city instead of a map")
      ->check(CLI::Range(1, 2000))
      ->excludes(map_option);
  app.add_option("--city-seed", city_seed, "seed of the synthetic city")->capture_default_str();
  app.add_option("--start", start, "start: OSM node id or LAT,LON (nearest intersection); default: "
                                   "the intersection farthest from the mean position of all "
                                   "intersections, among those off dead-end stubs (the street "
                                   "graph's 2-core)");
  app.add_option("--goal", goal, "goal: OSM node id or LAT,LON; default: the intersection farthest "
                                 "from the start, off dead-end stubs too");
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
  app.add_option("--max-length-factor", max_length_factor,
                 "routes are at most this many times the shortest start->goal length")
      ->capture_default_str();
  app.add_option("--max-detour-m", max_detour_m,
                 "and at most this many metres longer than it")
      ->capture_default_str();
  auto* wa_option = app.add_option("--wa", wa, "weights of trajectory A")->delimiter(',');
  app.add_flag("--user-study", user_study,
               "trajectory A uses the user-study ground truth w ~ [-1, -0.1, -2, -5, -0.1]")
      ->excludes(wa_option);
  app.add_option("--wb", wb, "weights of trajectory B (needs A: --wa or --user-study)")->delimiter(',');
  app.add_option("-o,--output", output, "SVG file to write")->required();
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;

  if (!db.empty()) {
    try {
      CRED_CHECK_ARG(!session.empty() && round > 0, "--db needs --session and --round");
      const std::string svg = DrawRecordedRound(db, session, round);
      std::ofstream out(output, std::ios::binary);
      out << svg;
      out.close();
      CRED_CHECK_ARG(out.good(), "cannot write '" << output << "'");
      std::cout << "round " << round << " of " << session << " -> " << output << "\n";
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "cred-draw: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    CRED_CHECK_ARG(wb.empty() || !wa.empty() || user_study, "--wb needs trajectory A: give --wa or --user-study");
    cred::NavigationDomain::Options options;
    options.map_path = map;
    if (!start.empty()) options.start = ParseNode(start, "--start");
    if (!goal.empty()) options.goal = ParseNode(goal, "--goal");
    options.terrain_set = cred::TerrainSetByName(terrain_set);
    options.base_terrain_seed = terrain_seed;
    options.num_segments = segments;
    options.max_length_factor = max_length_factor;
    options.max_detour_m = max_detour_m;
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
              << ", routes up to " << std::lround(domain->max_length_m()) << " m" << ", theta " << Format(env_theta) << "\n";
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
