#include "domains/registry.h"

#include <algorithm>

#include "common/check.h"
#include "common/json_integer.h"
#include "domains/lunar_lander/lunar_lander_domain.h"
#include "domains/navigation/navigation_domain.h"
#include "domains/tabletop/tabletop_domain.h"

namespace cred {
namespace {

NodeSpec ParseNodeSpec(const nlohmann::json& value, const char* key) {
  if (value.is_number_integer()) return NodeSpec::Id(value.get<int64_t>());
  CRED_CHECK_ARG(value.is_array() && value.size() == 2 && value[0].is_number() &&
                     value[1].is_number(),
                 "domain config '" << key << "' must be an OSM node id or [lat, lon], got "
                                   << value.dump());
  return NodeSpec::At(value[0].get<double>(), value[1].get<double>());
}

std::unique_ptr<Domain> MakeNavigation(const nlohmann::json& config) {
  static const std::vector<std::string> kKeys = {"name",         "map",      "start",
                                                 "goal",         "terrain_set", "segments",
                                                 "terrain_seed", "max_length_factor", "max_detour_m",
                                                 "length_unit_m"};
  for (auto it = config.begin(); it != config.end(); ++it) {
    CRED_CHECK_ARG(std::find(kKeys.begin(), kKeys.end(), it.key()) != kKeys.end(),
                   "unknown navigation config key '" << it.key() << "'");
  }
  NavigationDomain::Options options;
  try {
    if (config.contains("map")) options.map_path = config.at("map").get<std::string>();
    if (config.contains("start")) options.start = ParseNodeSpec(config["start"], "start");
    if (config.contains("goal")) options.goal = ParseNodeSpec(config["goal"], "goal");
    if (config.contains("terrain_set")) {
      options.terrain_set = TerrainSetByName(config.at("terrain_set").get<std::string>());
    }
    if (config.contains("segments"))
      options.num_segments = GetInteger<int>(config.at("segments"), "segments");
    if (config.contains("terrain_seed")) {
      options.base_terrain_seed = GetInteger<uint64_t>(config.at("terrain_seed"), "terrain_seed");
    }
    if (config.contains("max_length_factor"))
      options.max_length_factor = config.at("max_length_factor").get<double>();
    if (config.contains("max_detour_m")) options.max_detour_m = config.at("max_detour_m").get<double>();
    if (config.contains("length_unit_m")) {
      options.length_unit_m = config.at("length_unit_m").get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    CRED_CHECK_ARG(false, "bad navigation config " << config.dump() << ": " << e.what());
  }
  return std::make_unique<NavigationDomain>(options);
}

std::unique_ptr<Domain> MakeLunarLander(const nlohmann::json& config) {
  static const std::vector<std::string> kKeys = {"name",           "seed",           "turbulence_power",
                                                 "default_wind_power", "cem_iterations", "cem_population",
                                                 "cem_elites",     "search_velocity_iterations",
                                                 "search_position_iterations"};
  for (auto it = config.begin(); it != config.end(); ++it) {
    CRED_CHECK_ARG(std::find(kKeys.begin(), kKeys.end(), it.key()) != kKeys.end(),
                   "unknown lunar-lander config key '" << it.key() << "'");
  }
  LunarLanderDomain::Options options;
  try {
    if (config.contains("seed")) options.seed = GetInteger<uint64_t>(config.at("seed"), "seed");
    if (config.contains("turbulence_power"))
      options.turbulence_power = config.at("turbulence_power").get<double>();
    if (config.contains("default_wind_power"))
      options.default_wind_power = config.at("default_wind_power").get<double>();
    if (config.contains("cem_iterations"))
      options.planner.iterations = GetInteger<int>(config.at("cem_iterations"), "cem_iterations");
    if (config.contains("cem_population"))
      options.planner.population = GetInteger<int>(config.at("cem_population"), "cem_population");
    if (config.contains("cem_elites"))
      options.planner.elites = GetInteger<int>(config.at("cem_elites"), "cem_elites");
    if (config.contains("search_velocity_iterations"))
      options.planner.search_velocity_iterations =
          GetInteger<int>(config.at("search_velocity_iterations"), "search_velocity_iterations");
    if (config.contains("search_position_iterations"))
      options.planner.search_position_iterations =
          GetInteger<int>(config.at("search_position_iterations"), "search_position_iterations");
  } catch (const nlohmann::json::exception& e) {
    CRED_CHECK_ARG(false, "bad lunar-lander config " << config.dump() << ": " << e.what());
  }
  return std::make_unique<LunarLanderDomain>(options);
}

std::unique_ptr<Domain> MakeTabletop(const nlohmann::json& config) {
  static const std::vector<std::string> kKeys = {"name", "vae", "features", "chomp_waypoints",
                                                 "chomp_iterations"};
  for (auto it = config.begin(); it != config.end(); ++it) {
    CRED_CHECK_ARG(std::find(kKeys.begin(), kKeys.end(), it.key()) != kKeys.end(),
                   "unknown tabletop config key '" << it.key() << "'");
  }
  TabletopDomain::Options options;
  try {
    if (config.contains("vae")) options.vae_path = config.at("vae").get<std::string>();
    if (config.contains("features")) options.feature_set = config.at("features").get<std::string>();
    if (config.contains("chomp_waypoints"))
      options.planner.waypoints = GetInteger<int>(config.at("chomp_waypoints"), "chomp_waypoints");
    if (config.contains("chomp_iterations"))
      options.planner.iterations =
          GetInteger<int>(config.at("chomp_iterations"), "chomp_iterations");
  } catch (const nlohmann::json::exception& e) {
    CRED_CHECK_ARG(false, "bad tabletop config " << config.dump() << ": " << e.what());
  }
  return std::make_unique<TabletopDomain>(options);
}

}  // namespace

const std::vector<std::string>& DomainNames() {
  static const std::vector<std::string> kNames = {"navigation", "lunar-lander", "tabletop"};
  return kNames;
}

nlohmann::json DefaultDomainConfig(const std::string& name) {
  if (name == "navigation") {
    const NavigationDomain::Options d;
    return {{"name", "navigation"},        {"map", d.map_path},
            {"terrain_set", d.terrain_set.name}, {"segments", d.num_segments},
            {"terrain_seed", d.base_terrain_seed}, {"max_length_factor", d.max_length_factor},
            {"max_detour_m", d.max_detour_m},
            {"length_unit_m", d.length_unit_m}};
  }
  if (name == "lunar-lander") {
    const LunarLanderDomain::Options d;
    return {{"name", "lunar-lander"},
            {"seed", d.seed},
            {"turbulence_power", d.turbulence_power},
            {"default_wind_power", d.default_wind_power},
            {"cem_iterations", d.planner.iterations},
            {"cem_population", d.planner.population},
            {"cem_elites", d.planner.elites},
            {"search_velocity_iterations", d.planner.search_velocity_iterations},
            {"search_position_iterations", d.planner.search_position_iterations}};
  }
  if (name == "tabletop") {
    const TabletopDomain::Options d;
    return {{"name", "tabletop"},
            {"vae", d.vae_path},
            {"features", d.feature_set},
            {"chomp_waypoints", d.planner.waypoints},
            {"chomp_iterations", d.planner.iterations}};
  }
  std::string valid;
  for (const auto& n : DomainNames()) valid += (valid.empty() ? "" : ", ") + n;
  CRED_CHECK_ARG(false, "unknown domain '" << name << "' (valid: " << valid << ")");
  return {};  // not reached
}

std::unique_ptr<Domain> MakeDomain(const nlohmann::json& config) {
  CRED_CHECK_ARG(config.is_object() && config.contains("name") && config["name"].is_string(),
                 "domain config must be an object with a string \"name\", got " << config.dump());
  const std::string name = config["name"].get<std::string>();
  if (name == "navigation") return MakeNavigation(config);
  if (name == "lunar-lander") return MakeLunarLander(config);
  if (name == "tabletop") return MakeTabletop(config);
  DefaultDomainConfig(name);  // throws, listing the valid names
  return nullptr;
}

}  // namespace cred
