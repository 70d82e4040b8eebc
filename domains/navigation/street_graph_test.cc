#include "domains/navigation/street_graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <map>
#include <set>

#include "common/check.h"
#include "domains/navigation/osm_import.h"
#include "domains/navigation/synthetic_city.h"
#include "domains/navigation/terrain.h"
#include "domains/navigation/test_maps.h"

namespace cred {
namespace {

using ::testing::HasSubstr;
using testing::SharedMap;
using testing::WriteTempFile;

bool StronglyConnected(const StreetGraph& g) {
  for (bool forward : {true, false})
    for (int hops : HopDistances(g, 0, forward))
      if (hops < 0) return false;
  return true;
}

void ExpectConsistentGeometry(const StreetGraph& g) {
  for (const StreetSegment& s : g.segments) {
    double length = 0.0;
    for (size_t i = 1; i < s.geometry.size(); ++i) length += HaversineMeters(s.geometry[i - 1], s.geometry[i]);
    EXPECT_NEAR(s.length_m, length, 1e-6);
    EXPECT_EQ(s.geometry.front().lat, g.nodes[s.from].position.lat);
    EXPECT_EQ(s.geometry.back().lon, g.nodes[s.to].position.lon);
  }
  EXPECT_NO_THROW(CheckStreetGraph(g));
}

// Expects InvalidArgument whose message names `path`.
void ExpectLoadError(const std::string& path) {
  try {
    LoadStreetGraph(path);
    ADD_FAILURE() << "loading " << path << " did not throw";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST(Haversine, MatchesKnownDistances) {
  // One degree of latitude on the mean-radius sphere.
  EXPECT_NEAR(HaversineMeters({0, 0}, {1, 0}), 111195.08, 0.01);
  EXPECT_NEAR(HaversineMeters({37.8, -122.3}, {37.8, -122.3}), 0.0, 1e-9);
  // Symmetric.
  EXPECT_DOUBLE_EQ(HaversineMeters({37.8, -122.3}, {37.81, -122.29}),
                   HaversineMeters({37.81, -122.29}, {37.8, -122.3}));
}

TEST(LoadStreetGraph, DefaultMapHasStableCounts) {
  const StreetGraph g = LoadStreetGraph(kDefaultMapPath);
  EXPECT_EQ(g.num_nodes(), 49);
  EXPECT_EQ(g.segments.size(), 63u);
  EXPECT_EQ(g.num_edges(), 126);  // every street both ways: a sidewalk robot
  EXPECT_NEAR(g.TotalLengthMeters(), 8006.0, 0.5);
  EXPECT_EQ(g.attribution, "© OpenStreetMap contributors");
  EXPECT_TRUE(StronglyConnected(g));
  ExpectConsistentGeometry(g);
  // Nodes are sorted by OSM id and findable.
  for (int i = 0; i < g.num_nodes(); ++i) EXPECT_EQ(g.FindNode(g.nodes[i].id), i);
  EXPECT_EQ(g.FindNode(-5), -1);
}

TEST(LoadStreetGraph, AguascalientesPbf) {
  const std::string path = SharedMap("aguascalientes.osm.pbf");
  CRED_REQUIRE_MAP(path);
  const StreetGraph g = LoadStreetGraph(path);
  EXPECT_EQ(g.num_nodes(), 1003);
  EXPECT_EQ(g.segments.size(), 1374u);
  EXPECT_TRUE(StronglyConnected(g));
  ExpectConsistentGeometry(g);
}

TEST(LoadStreetGraph, NorthBayreuthGz) {
  const std::string path = SharedMap("north-bayreuth.osm.gz");
  CRED_REQUIRE_MAP(path);
  const StreetGraph g = LoadStreetGraph(path);
  EXPECT_EQ(g.num_nodes(), 2679);
  EXPECT_EQ(g.segments.size(), 3423u);
  EXPECT_TRUE(StronglyConnected(g));
}

// A plus-shaped crossing (ways 10 and 11 through node 1), a motorway the robot
// may not use, a one-way footway loop 4 -> 7 -> 2, a one-way footway dead end
// 3 -> 8 (no way back: not strongly connected), and a building.
const char* kSmallMap = R"(<?xml version="1.0" encoding="UTF-8"?>
<osm version="0.6">
  <node id="1" lat="37.8000" lon="-122.3000"/>
  <node id="2" lat="37.8010" lon="-122.3000"/>
  <node id="3" lat="37.7990" lon="-122.3000"/>
  <node id="4" lat="37.8000" lon="-122.2990"/>
  <node id="5" lat="37.8000" lon="-122.3010"/>
  <node id="6" lat="37.8000" lon="-122.2980"/>
  <node id="7" lat="37.8010" lon="-122.2990"/>
  <node id="8" lat="37.7980" lon="-122.3000"/>
  <way id="10"><nd ref="2"/><nd ref="1"/><nd ref="3"/>
    <tag k="highway" v="residential"/><tag k="oneway" v="yes"/><tag k="surface" v="asphalt"/></way>
  <way id="11"><nd ref="5"/><nd ref="1"/><nd ref="4"/><tag k="highway" v="footway"/></way>
  <way id="12"><nd ref="4"/><nd ref="6"/><tag k="highway" v="motorway"/></way>
  <way id="13"><nd ref="4"/><nd ref="7"/><nd ref="2"/>
    <tag k="highway" v="footway"/><tag k="oneway" v="yes"/></way>
  <way id="14"><nd ref="3"/><nd ref="8"/><tag k="highway" v="path"/><tag k="oneway:foot" v="yes"/></way>
  <way id="15"><nd ref="5"/><nd ref="6"/><nd ref="8"/><nd ref="5"/><tag k="building" v="yes"/></way>
</osm>
)";

TEST(LoadStreetGraph, SplitsAtIntersectionsAndRespectsPedestrianOneways) {
  const StreetGraph g = LoadStreetGraph(WriteTempFile("small.osm", kSmallMap));
  // Nodes 6 (motorway only) and 8 (one-way dead end) are gone; 7 is inside a way.
  std::vector<int64_t> ids;
  for (const StreetNode& n : g.nodes) ids.push_back(n.id);
  EXPECT_EQ(ids, (std::vector<int64_t>{1, 2, 3, 4, 5}));
  ASSERT_EQ(g.segments.size(), 5u);
  std::map<int64_t, int> per_way;
  for (const StreetSegment& s : g.segments) ++per_way[s.way_id];
  EXPECT_EQ(per_way, (std::map<int64_t, int>{{10, 2}, {11, 2}, {13, 1}}));
  for (const StreetSegment& s : g.segments) {
    if (s.way_id == 13) {
      // oneway on a footway binds the robot; the loop keeps its geometry via node 7.
      EXPECT_TRUE(s.forward);
      EXPECT_FALSE(s.backward);
      EXPECT_EQ(s.geometry.size(), 3u);
    } else {
      // oneway on a residential street is for cars; the sidewalk goes both ways.
      EXPECT_TRUE(s.forward && s.backward);
    }
    if (s.way_id == 10) {
      EXPECT_EQ(s.surface, "asphalt");
    }
  }
  EXPECT_EQ(g.num_edges(), 9);
  EXPECT_TRUE(StronglyConnected(g));
  ExpectConsistentGeometry(g);
}

TEST(LoadStreetGraph, ReadsGzipCompressedXml) {
  const std::string path = WriteTempFile("small.osm.gz", "");
  gzFile out = gzopen(path.c_str(), "wb");
  ASSERT_NE(out, nullptr);
  ASSERT_GT(gzputs(out, kSmallMap), 0);
  gzclose(out);
  EXPECT_EQ(LoadStreetGraph(path).num_nodes(), 5);
}

TEST(LoadStreetGraph, BadFilesGiveClearErrors) {
  ExpectLoadError("/nonexistent/dir/map.osm");
  ExpectLoadError(WriteTempFile("garbage.osm", "this is not <xml at all & <<"));
  ExpectLoadError(WriteTempFile("garbage.osm.pbf", std::string(4096, '\x7f')));
  ExpectLoadError(WriteTempFile("garbage.osm.bz2", "BZh9 not really bzip2"));
  ExpectLoadError(WriteTempFile("map.txt", kSmallMap));
  ExpectLoadError(WriteTempFile("nostreets.osm", R"(<?xml version="1.0"?>
<osm version="0.6">
  <node id="1" lat="1.0" lon="1.0"/><node id="2" lat="1.001" lon="1.0"/><node id="3" lat="1.0" lon="1.001"/>
  <way id="5"><nd ref="1"/><nd ref="2"/><nd ref="3"/><nd ref="1"/><tag k="building" v="yes"/></way>
  <way id="6"><nd ref="1"/><nd ref="2"/><tag k="highway" v="motorway"/></way>
</osm>
)"));
  // Streets whose nodes are all missing from the extract are no streets either.
  ExpectLoadError(WriteTempFile("nonodes.osm", R"(<?xml version="1.0"?>
<osm version="0.6"><way id="5"><nd ref="1"/><nd ref="2"/><tag k="highway" v="residential"/></way></osm>
)"));
}

TEST(MakeStreetGraph, RejectsBadInput) {
  std::vector<StreetNode> nodes = {{1, {0, 0}}, {2, {0, 0.001}}};
  StreetSegment s;
  s.from = 0;
  s.to = 5;
  s.geometry = {{0, 0}, {0, 0.001}};
  EXPECT_THROW(MakeStreetGraph(nodes, {s}, "test", ""), InvalidArgument);
  s.to = 1;
  s.length_m = std::nan("");
  EXPECT_THROW(MakeStreetGraph(nodes, {s}, "test", ""), InvalidArgument);
  s.length_m = 10;
  EXPECT_THROW(MakeStreetGraph({{1, {95, 0}}, {2, {0, 0}}}, {s}, "test", ""), InvalidArgument);
  EXPECT_THROW(MakeStreetGraph({{1, {0, 0}}, {1, {0, 0.001}}}, {s}, "test", ""), InvalidArgument);
  EXPECT_NO_THROW(MakeStreetGraph(nodes, {s}, "test", ""));
}

TEST(ShortestPathEdges, FindsTheCheaperOfTwoRoutes) {
  SyntheticCityOptions options;
  options.blocks = 1;  // a square: two routes between opposite corners
  options.missing_street_fraction = 0.0;
  const StreetGraph g = MakeSyntheticCity(options);
  std::vector<double> cost(g.num_edges(), 1.0);
  const int from = g.FindNode(1), to = g.FindNode(4);
  double total = 0.0;
  std::vector<int> path = ShortestPathEdges(g, cost, from, to, &total);
  EXPECT_EQ(path.size(), 2u);
  EXPECT_DOUBLE_EQ(total, 2.0);
  // Make the first route's first step expensive: the other route wins.
  cost[path[0]] = 5.0;
  std::vector<int> other = ShortestPathEdges(g, cost, from, to, &total);
  EXPECT_NE(other[0], path[0]);
  EXPECT_DOUBLE_EQ(total, 2.0);
  cost[0] = -1.0;
  EXPECT_THROW(ShortestPathEdges(g, cost, from, to), InvalidArgument);
  EXPECT_THROW(ShortestPathEdges(g, std::vector<double>(3, 1.0), from, to), InvalidArgument);
}

TEST(SyntheticCity, IsAJitteredGridWithMixedSurfaces) {
  SyntheticCityOptions options;
  options.blocks = 4;
  options.missing_street_fraction = 0.0;
  const StreetGraph g = MakeSyntheticCity(options);
  EXPECT_EQ(g.num_nodes(), 25);
  EXPECT_EQ(g.segments.size(), 40u);
  EXPECT_EQ(g.num_edges(), 80);
  EXPECT_TRUE(g.attribution.empty());
  EXPECT_TRUE(StronglyConnected(g));
  ExpectConsistentGeometry(g);
  std::set<std::string> surfaces;
  for (const StreetSegment& s : g.segments) {
    // Jitter 0.2 moves each end at most 0.2 blocks in x and y.
    EXPECT_GT(s.length_m, 100.0 * 0.6 - 1e-6);
    EXPECT_LT(s.length_m, 100.0 * std::hypot(1.4, 0.4) + 1e-6);
    surfaces.insert(s.surface);
  }
  EXPECT_GE(surfaces.size(), 3u);  // untagged plus several surfaces
  EXPECT_TRUE(surfaces.count(""));
}

TEST(SyntheticCity, IsReproducibleFromItsSeed) {
  SyntheticCityOptions options;
  options.blocks = 8;
  const StreetGraph a = MakeSyntheticCity(options), b = MakeSyntheticCity(options);
  ASSERT_EQ(a.num_edges(), b.num_edges());
  for (int i = 0; i < a.num_nodes(); ++i) EXPECT_EQ(a.nodes[i].position.lat, b.nodes[i].position.lat);
  options.seed = 2;
  const StreetGraph c = MakeSyntheticCity(options);
  EXPECT_NE(a.nodes[0].position.lat, c.nodes[0].position.lat);
  // Missing streets leave a strongly connected largest part.
  EXPECT_LT(a.segments.size(), 2u * 8 * 9);
  EXPECT_TRUE(StronglyConnected(a));
}

TEST(SyntheticCity, RejectsBadOptions) {
  SyntheticCityOptions options;
  options.blocks = 0;
  EXPECT_THROW(MakeSyntheticCity(options), InvalidArgument);
  options = {};
  options.block_length_m = -1;
  EXPECT_THROW(MakeSyntheticCity(options), InvalidArgument);
  options = {};
  options.jitter = 0.6;
  EXPECT_THROW(MakeSyntheticCity(options), InvalidArgument);
  options = {};
  options.tagged_fraction = std::nan("");
  EXPECT_THROW(MakeSyntheticCity(options), InvalidArgument);
  options = {};
  options.origin = {91.0, 0.0};
  EXPECT_THROW(MakeSyntheticCity(options), InvalidArgument);
}

TEST(TerrainSet, MapsOsmSurfaces) {
  const TerrainSet d = DefaultTerrainSet(), full = FullTerrainSet();
  ASSERT_EQ(d.size(), 5);
  ASSERT_EQ(full.size(), 5);
  // Brick is on the map in both sets but a feature only in "full".
  EXPECT_FALSE(d.types[4].reported);
  EXPECT_TRUE(full.types[4].reported);
  auto name = [](const TerrainSet& set, const std::string& surface) {
    const int t = set.FromOsmSurface(surface);
    return t < 0 ? std::string("-") : set.types[t].name;
  };
  EXPECT_EQ(name(d, "asphalt"), "asphalt");
  EXPECT_EQ(name(d, "paved"), "paved");
  EXPECT_EQ(name(d, "concrete:plates"), "concrete");
  EXPECT_EQ(name(d, "grass_paver"), "grass");
  EXPECT_EQ(name(d, "gravel"), "grass");
  EXPECT_EQ(name(d, "paving_stones"), "brick");
  EXPECT_EQ(name(full, "paving_stones"), "brick");
  EXPECT_EQ(name(full, "sett"), "brick");
  EXPECT_EQ(name(d, ""), "-");
  EXPECT_EQ(name(d, "metal"), "-");
  EXPECT_EQ(TerrainSetByName("full").size(), 5);
  EXPECT_THROW(TerrainSetByName("gravel"), InvalidArgument);
}

TEST(TerrainSet, ThetaIntervals) {
  const TerrainSet d = DefaultTerrainSet();
  EXPECT_EQ(d.FromTheta(0.0), 0);
  EXPECT_EQ(d.FromTheta(0.1999), 0);
  EXPECT_EQ(d.FromTheta(0.2), 1);
  EXPECT_EQ(d.FromTheta(0.79), 3);
  EXPECT_EQ(d.FromTheta(1.0), 4);
  for (int t = 0; t < d.size(); ++t) EXPECT_EQ(d.FromTheta(d.ThetaOf(t)), t);
  EXPECT_THROW(d.FromTheta(1.01), InvalidArgument);
  EXPECT_THROW(d.FromTheta(std::nan("")), InvalidArgument);
}

TEST(TerrainSet, RejectsInconsistentTables) {
  TerrainSet set = DefaultTerrainSet();
  set.types[1].osm_surfaces.push_back("asphalt");
  EXPECT_THROW(CheckTerrainSet(set), InvalidArgument);
  set = DefaultTerrainSet();
  set.types[0].name = "grass";
  EXPECT_THROW(CheckTerrainSet(set), InvalidArgument);
  set = DefaultTerrainSet();
  for (TerrainType& t : set.types) t.base_probability = 0.0;
  EXPECT_THROW(CheckTerrainSet(set), InvalidArgument);
  EXPECT_THROW(CheckTerrainSet(TerrainSet{"empty", {}}), InvalidArgument);
}

TEST(AssignBaseTerrain, FollowsTagsAndSeedsUntaggedWaysWhole) {
  const StreetGraph g = LoadStreetGraph(kDefaultMapPath);
  const TerrainSet set = DefaultTerrainSet();
  const std::vector<int> a = AssignBaseTerrain(g, set, 1);
  EXPECT_EQ(a, AssignBaseTerrain(g, set, 1));
  std::map<int64_t, std::set<int>> per_way;
  for (size_t i = 0; i < g.segments.size(); ++i) {
    per_way[g.segments[i].way_id].insert(a[i]);
    if (g.segments[i].surface == "asphalt") {
      EXPECT_EQ(set.types[a[i]].name, "asphalt");
    }
  }
  for (const auto& [way, terrains] : per_way) EXPECT_EQ(terrains.size(), 1u) << "way " << way;
  EXPECT_NE(a, AssignBaseTerrain(g, set, 2));
}

TEST(AssignBaseTerrain, DrawsUntaggedWaysWithTheBaseProbabilities) {
  SyntheticCityOptions options;
  options.blocks = 40;
  options.tagged_fraction = 0.0;
  const StreetGraph g = MakeSyntheticCity(options);
  const TerrainSet set = DefaultTerrainSet();
  std::vector<double> share(set.size(), 0.0);
  for (int t : AssignBaseTerrain(g, set, 3)) share[t] += 1.0 / g.segments.size();
  for (int t = 0; t < set.size(); ++t) EXPECT_NEAR(share[t], set.types[t].base_probability, 0.03);
}

}  // namespace
}  // namespace cred
