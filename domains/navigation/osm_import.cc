#include "domains/navigation/osm_import.h"

#include <algorithm>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <osmium/handler.hpp>
#include <osmium/io/any_input.hpp>
#include <osmium/osm/node.hpp>
#include <osmium/osm/way.hpp>
#include <osmium/visitor.hpp>
#include <unordered_map>
#include <utility>

#include "common/check.h"

namespace cred {

namespace {

struct NodeLocation {
  int64_t id;
  LatLon position;
};

struct KeptWay {
  int64_t id;
  std::string highway;
  std::string surface;
  bool forward;
  bool backward;
  std::vector<int64_t> refs;
};

bool IsOneOf(const char* value, std::initializer_list<const char*> options) {
  if (!value) return false;
  for (const char* o : options)
    if (std::strcmp(value, o) == 0) return true;
  return false;
}

// Collects node locations and the ways the robot may use, in one pass; the
// geometry is joined afterwards, so the file's element order does not matter.
class Collector : public osmium::handler::Handler {
 public:
  explicit Collector(const StreetImportOptions& options) : options_(options) {}

  void node(const osmium::Node& node) {
    if (node.location().valid())
      locations.push_back({node.id(), {node.location().lat(), node.location().lon()}});
  }

  void way(const osmium::Way& way) {
    const osmium::TagList& tags = way.tags();
    const char* highway = tags.get_value_by_key("highway");
    if (!highway || std::find(options_.highways.begin(), options_.highways.end(), highway) ==
                        options_.highways.end())
      return;
    if (IsOneOf(tags.get_value_by_key("area"), {"yes"})) return;
    const char* foot = tags.get_value_by_key("foot");
    if (IsOneOf(foot, {"no", "private"})) return;
    if (IsOneOf(tags.get_value_by_key("access"), {"no", "private"}) &&
        !IsOneOf(foot, {"yes", "designated", "permissive"}))
      return;
    KeptWay kept{way.id(), highway, "", true, true, {}};
    if (const char* surface = tags.get_value_by_key("surface")) kept.surface = surface;
    const char* oneway = tags.get_value_by_key("oneway:foot");
    if (!oneway && IsOneOf(highway, {"footway", "pedestrian", "path"}))
      oneway = tags.get_value_by_key("oneway");
    if (IsOneOf(oneway, {"yes", "true", "1"})) kept.backward = false;
    if (IsOneOf(oneway, {"-1", "reverse"})) kept.forward = false;
    for (const osmium::NodeRef& ref : way.nodes()) kept.refs.push_back(ref.ref());
    ways.push_back(std::move(kept));
  }

  std::vector<NodeLocation> locations;
  std::vector<KeptWay> ways;

 private:
  const StreetImportOptions& options_;
};

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::vector<std::string> StreetImportOptions::DefaultRobotHighways() {
  return {"primary",     "primary_link", "secondary",     "secondary_link", "tertiary",
          "tertiary_link", "unclassified", "residential", "living_street",  "service",
          "road",        "pedestrian",   "footway",       "path",           "cycleway",
          "track"};
}

StreetGraph LoadStreetGraph(const std::string& path, const StreetImportOptions& options) {
  CRED_CHECK_ARG(!options.highways.empty(), "no highway classes are allowed, so '" << path
                                                                                   << "' can have no streets");
  CRED_CHECK_ARG(EndsWith(path, ".osm") || EndsWith(path, ".osm.bz2") || EndsWith(path, ".osm.gz") ||
                     EndsWith(path, ".pbf"),
                 "map file '" << path << "' is not .osm, .osm.bz2, .osm.gz or .osm.pbf");
  std::error_code ec;
  CRED_CHECK_ARG(std::filesystem::is_regular_file(path, ec),
                 "map file '" << path << "' does not exist or is not a regular file");
  CRED_CHECK_ARG(std::ifstream(path, std::ios::binary).good(), "map file '" << path << "' cannot be read");

  Collector collector(options);
  try {
    osmium::io::Reader reader{path, osmium::osm_entity_bits::node | osmium::osm_entity_bits::way};
    osmium::apply(reader, collector);
    reader.close();
  } catch (const std::exception& e) {
    CRED_CHECK_ARG(false, "cannot read map file '" << path << "': " << e.what());
  }

  std::sort(collector.locations.begin(), collector.locations.end(),
            [](const NodeLocation& a, const NodeLocation& b) { return a.id < b.id; });
  auto locate = [&](int64_t id) -> const NodeLocation* {
    auto it = std::lower_bound(collector.locations.begin(), collector.locations.end(), id,
                               [](const NodeLocation& n, int64_t v) { return n.id < v; });
    return (it != collector.locations.end() && it->id == id) ? &*it : nullptr;
  };

  // Runs: the parts of each way whose nodes are all in the extract.
  struct Run {
    size_t way;
    std::vector<const NodeLocation*> nodes;
  };
  std::vector<Run> runs;
  for (size_t w = 0; w < collector.ways.size(); ++w) {
    Run run{w, {}};
    auto flush = [&] {
      if (run.nodes.size() >= 2) runs.push_back(run);
      run.nodes.clear();
    };
    for (int64_t ref : collector.ways[w].refs) {
      const NodeLocation* loc = locate(ref);
      if (!loc) {
        flush();
      } else if (run.nodes.empty() || run.nodes.back() != loc) {
        run.nodes.push_back(loc);
      }
    }
    flush();
  }

  // Intersections: run ends and nodes used more than once.
  std::unordered_map<int64_t, int> uses;
  for (const Run& run : runs)
    for (const NodeLocation* n : run.nodes) ++uses[n->id];
  for (const Run& run : runs) {
    uses[run.nodes.front()->id] += 2;
    uses[run.nodes.back()->id] += 2;
  }
  std::vector<StreetNode> nodes;
  std::unordered_map<int64_t, int> index;
  auto node_index = [&](const NodeLocation* n) {
    auto [it, inserted] = index.emplace(n->id, static_cast<int>(nodes.size()));
    if (inserted) nodes.push_back({n->id, n->position});
    return it->second;
  };

  std::vector<StreetSegment> segments;
  for (const Run& run : runs) {
    const KeptWay& way = collector.ways[run.way];
    StreetSegment segment;
    segment.way_id = way.id;
    segment.highway = way.highway;
    segment.surface = way.surface;
    segment.forward = way.forward;
    segment.backward = way.backward;
    segment.from = node_index(run.nodes.front());
    segment.geometry = {run.nodes.front()->position};
    for (size_t i = 1; i < run.nodes.size(); ++i) {
      segment.length_m += HaversineMeters(segment.geometry.back(), run.nodes[i]->position);
      segment.geometry.push_back(run.nodes[i]->position);
      if (uses[run.nodes[i]->id] >= 2) {
        segment.to = node_index(run.nodes[i]);
        segments.push_back(segment);
        segment.from = segment.to;
        segment.geometry = {run.nodes[i]->position};
        segment.length_m = 0.0;
      }
    }
  }
  CRED_CHECK_ARG(!segments.empty(), "map file '" << path << "' has no streets a delivery robot may use");
  return MakeStreetGraph(std::move(nodes), std::move(segments), path, "© OpenStreetMap contributors");
}

}  // namespace cred
