#pragma once
// Terrain types as data: each has a feature name, the OSM surface= values that
// map to it, its share of the untagged streets, and a drawing colour. The
// planner only sees terrain indices; nothing else names a terrain.

#include <cstdint>
#include <string>
#include <vector>

#include "domains/navigation/street_graph.h"

namespace cred {

struct TerrainType {
  std::string name;                       // feature name, e.g. "asphalt"
  std::vector<std::string> osm_surfaces;  // surface= values that mean this terrain
  double base_probability = 0.0;          // share of untagged ways given this terrain
  std::string colour;                     // SVG colour of its streets
  // false: the distance on this terrain is not a feature of its own; it is
  // what remains of the length. One unreported terrain keeps the features
  // free of the exact collinearity length = Σ terrain distances, under which
  // adding c to the length weight and −c to every terrain weight would give
  // the same reward on every route (so no answer could tell them apart).
  bool reported = true;
};

struct TerrainSet {
  std::string name;
  std::vector<TerrainType> types;

  int size() const { return static_cast<int>(types.size()); }
  // Terrain index of an OSM surface= value, or -1 when it names none of them.
  int FromOsmSurface(const std::string& surface) const;
  // θ_k in [0, 1] → terrain index min(T−1, floor(θ_k·T)).
  int FromTheta(double theta) const;
  // The centre of terrain t's θ interval, (t + 0.5) / T.
  double ThetaOf(int terrain) const;
};

// "default": {paved, grass, asphalt, concrete}, the paper's user-study
// features (d = 5 with length). Brick-like surfaces (paving_stones, sett,
// cobblestone, bricks) count as paved. Untagged ways: paved 0.35, grass 0.15,
// asphalt 0.35, concrete 0.15.
TerrainSet DefaultTerrainSet();
// "full": the default set plus brick (d = 6), which then takes the brick-like
// surfaces. Untagged ways: paved 0.3, grass 0.15, asphalt 0.3, concrete 0.15,
// brick 0.1.
// Both sets map asphalt/chipseal → asphalt, paved → paved, concrete,
// concrete:plates, concrete:lanes → concrete, and the soft unpaved surfaces
// (grass, grass_paver, unpaved, ground, dirt, earth, gravel, fine_gravel,
// compacted) → grass ("allowed but slow"). Other values count as untagged.
TerrainSet FullTerrainSet();
// "default" or "full"; throws InvalidArgument otherwise.
TerrainSet TerrainSetByName(const std::string& name);

// Throws InvalidArgument unless the set has at least one terrain, unique
// names, no surface mapped twice, finite probabilities >= 0 with a positive sum.
void CheckTerrainSet(const TerrainSet& set);

// The base terrain of every segment: its surface= tag when the set maps it,
// else a draw from the base probabilities seeded by (seed, way id), so a whole
// OSM way shares one terrain (as a real street does) and alternative routes
// differ street by street. Independent of segment order.
std::vector<int> AssignBaseTerrain(const StreetGraph& graph, const TerrainSet& set, uint64_t seed);

}  // namespace cred
