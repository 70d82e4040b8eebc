#pragma once
// Builds a domain from its JSON configuration, so services, tools and
// experiments name domains the same way and a session's config_json fully
// determines its domain. Schema (all keys but "name" optional):
//
//   {"name": "navigation", "map": "<.osm|.osm.bz2|.osm.gz|.osm.pbf>",
//    "start": <OSM node id> | [lat, lon], "goal": <OSM node id> | [lat, lon],
//    "terrain_set": "default" | "full", "segments": 6, "terrain_seed": 1,
//    "max_length_factor": 1.2, "max_detour_m": 1000.0, "length_unit_m": 50.0}
//
//   {"name": "lunar-lander", "seed": 0, "turbulence_power": 0.0,
//    "default_wind_power": 10.0, "cem_iterations": 3, "cem_population": 12,
//    "cem_elites": 4, "search_velocity_iterations": 4,
//    "search_position_iterations": 2}
//
//   {"name": "tabletop", "vae": "<layout VAE weights file>",
//    "features": "groups" | "objects", "chomp_waypoints": 32,
//    "chomp_iterations": 30}

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/domain.h"

namespace cred {

// The names MakeDomain accepts.
const std::vector<std::string>& DomainNames();

// The configuration of `name` with every default spelled out.
nlohmann::json DefaultDomainConfig(const std::string& name);

// Throws InvalidArgument naming the offending key on an unknown domain, an
// unknown key, a value of the wrong type, or a map that cannot be loaded.
std::unique_ptr<Domain> MakeDomain(const nlohmann::json& config);

}  // namespace cred
