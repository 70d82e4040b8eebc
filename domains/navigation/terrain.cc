#include "domains/navigation/terrain.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "common/check.h"
#include "common/splitmix.h"

namespace cred {

namespace {

const std::vector<std::string> kAsphalt = {"asphalt", "chipseal"};
const std::vector<std::string> kPaved = {"paved"};
const std::vector<std::string> kConcrete = {"concrete", "concrete:plates", "concrete:lanes"};
const std::vector<std::string> kSoft = {"grass",  "grass_paver", "unpaved", "ground",   "dirt",
                                        "earth",  "gravel",      "fine_gravel", "compacted"};
const std::vector<std::string> kBrickLike = {"paving_stones", "sett", "cobblestone",
                                             "unhewn_cobblestone", "bricks", "brick"};

}  // namespace

int TerrainSet::FromOsmSurface(const std::string& surface) const {
  if (surface.empty()) return -1;
  for (int t = 0; t < size(); ++t) {
    const auto& s = types[t].osm_surfaces;
    if (std::find(s.begin(), s.end(), surface) != s.end()) return t;
  }
  return -1;
}

int TerrainSet::FromTheta(double theta) const {
  CRED_CHECK_ARG(std::isfinite(theta) && theta >= 0.0 && theta <= 1.0,
                 "theta coordinate " << theta << " is outside [0, 1]");
  return std::min(size() - 1, static_cast<int>(std::floor(theta * size())));
}

double TerrainSet::ThetaOf(int terrain) const {
  CRED_CHECK_ARG(terrain >= 0 && terrain < size(),
                 "terrain index " << terrain << " outside [0, " << size() << ")");
  return (terrain + 0.5) / size();
}

TerrainSet DefaultTerrainSet() {
  return {"default",
          {{"paved", kPaved, 0.3, "#9e9e9e"},
           {"grass", kSoft, 0.15, "#4caf50"},
           {"asphalt", kAsphalt, 0.3, "#37474f"},
           {"concrete", kConcrete, 0.15, "#d7b56d"},
           {"brick", kBrickLike, 0.1, "#b7472a", /*reported=*/false}}};
}

TerrainSet FullTerrainSet() {
  return {"full",
          {{"paved", kPaved, 0.3, "#9e9e9e"},
           {"grass", kSoft, 0.15, "#4caf50"},
           {"asphalt", kAsphalt, 0.3, "#37474f"},
           {"concrete", kConcrete, 0.15, "#d7b56d"},
           {"brick", kBrickLike, 0.1, "#b7472a"}}};
}

TerrainSet TerrainSetByName(const std::string& name) {
  if (name == "default") return DefaultTerrainSet();
  if (name == "full") return FullTerrainSet();
  CRED_CHECK_ARG(false, "unknown terrain set '" << name << "' (expected 'default' or 'full')");
  return {};
}

void CheckTerrainSet(const TerrainSet& set) {
  CRED_CHECK_ARG(set.size() >= 1, "terrain set '" << set.name << "' has no terrain types");
  std::set<std::string> names, surfaces;
  double total = 0.0;
  for (const TerrainType& t : set.types) {
    CRED_CHECK_ARG(!t.name.empty() && names.insert(t.name).second,
                   "terrain set '" << set.name << "' has an empty or repeated name '" << t.name << "'");
    CRED_CHECK_ARG(std::isfinite(t.base_probability) && t.base_probability >= 0.0,
                   "terrain '" << t.name << "' has base probability " << t.base_probability);
    total += t.base_probability;
    for (const std::string& s : t.osm_surfaces)
      CRED_CHECK_ARG(surfaces.insert(s).second,
                     "surface '" << s << "' is mapped to more than one terrain in '" << set.name << "'");
  }
  CRED_CHECK_ARG(total > 0.0, "terrain set '" << set.name << "' has base probabilities summing to 0");
}

std::vector<int> AssignBaseTerrain(const StreetGraph& graph, const TerrainSet& set, uint64_t seed) {
  CheckTerrainSet(set);
  double total = 0.0;
  for (const TerrainType& t : set.types) total += t.base_probability;
  std::vector<int> terrain(graph.segments.size());
  for (size_t i = 0; i < graph.segments.size(); ++i) {
    const StreetSegment& s = graph.segments[i];
    int t = set.FromOsmSurface(s.surface);
    if (t < 0) {
      const double u = SplitMix64(StreamSeed(seed, static_cast<uint64_t>(s.way_id))).Uniform() * total;
      double cumulative = 0.0;
      t = set.size() - 1;
      for (int k = 0; k < set.size(); ++k) {
        cumulative += set.types[k].base_probability;
        if (u < cumulative) {
          t = k;
          break;
        }
      }
    }
    terrain[i] = t;
  }
  return terrain;
}

}  // namespace cred
