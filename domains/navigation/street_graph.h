#pragma once
// The routable street network of the navigation domain: intersections joined
// by street segments, each segment with its geometry, haversine length and
// OSM tags. Both the OSM importer and the synthetic-city generator produce it.

#include <cstdint>
#include <string>
#include <vector>

namespace cred {

struct LatLon {
  double lat = 0.0;  // degrees north
  double lon = 0.0;  // degrees east
};

// Great-circle distance in metres (haversine, mean Earth radius 6371008.8 m).
double HaversineMeters(const LatLon& a, const LatLon& b);

struct StreetNode {
  int64_t id = 0;  // OSM node id (synthetic cities number their own)
  LatLon position;
};

// The piece of one street between two intersections (or a dead end).
struct StreetSegment {
  int from = 0;                  // node index where the geometry starts
  int to = 0;                    // node index where it ends
  double length_m = 0.0;         // haversine length along the geometry
  std::vector<LatLon> geometry;  // from ... to, both ends included
  int64_t way_id = 0;            // OSM way it was cut from
  std::string highway;           // OSM highway= class
  std::string surface;           // OSM surface= value, empty when untagged
  bool forward = true;           // the robot may go from -> to
  bool backward = true;          // the robot may go to -> from
};

// One direction of travel along a segment: the actions of the planner.
struct StreetEdge {
  int from = 0;
  int to = 0;
  int segment = 0;
  bool reversed = false;  // travels the segment's geometry backwards
};

struct StreetGraph {
  std::string source;       // file path or a description of the generator
  std::string attribution;  // data credit to print on maps ("" when none)
  std::vector<StreetNode> nodes;        // sorted by id, ids unique
  std::vector<StreetSegment> segments;
  std::vector<StreetEdge> edges;        // grouped by from node, then segment
  std::vector<int> out_offsets;         // node i's edges: [out_offsets[i], out_offsets[i+1])

  int num_nodes() const { return static_cast<int>(nodes.size()); }
  int num_edges() const { return static_cast<int>(edges.size()); }
  // Node index of an id, or -1.
  int FindNode(int64_t id) const;
  // Index of the node nearest (haversine) to p; lowest index on ties.
  int NearestNode(const LatLon& p) const;
  // Sum of all segment lengths in metres.
  double TotalLengthMeters() const;
};

// Builds a StreetGraph from intersections and segments whose from/to index
// `nodes`: drops self-loops and segments with no allowed direction, keeps the
// largest strongly connected part (ties: the one holding the lowest node id),
// sorts nodes by id, and numbers the directed edges. Throws InvalidArgument on
// bad indices, duplicate ids, non-finite coordinates or an empty result.
StreetGraph MakeStreetGraph(std::vector<StreetNode> nodes, std::vector<StreetSegment> segments,
                            std::string source, std::string attribution);

// Throws InvalidArgument unless graph has the invariants MakeStreetGraph
// establishes (used on graphs handed in from outside).
void CheckStreetGraph(const StreetGraph& graph);

// Dijkstra from `from` to `to` with per-edge non-negative costs; ties go to
// the lower edge index. Returns the edge sequence (empty when from == to) and
// sets *cost; throws InvalidArgument when `to` is unreachable.
std::vector<int> ShortestPathEdges(const StreetGraph& graph, const std::vector<double>& edge_costs,
                                   int from, int to, double* cost = nullptr);

// Fewest-hop distance from `source` to every node (forward = along edges) or
// from every node to `source` (forward = false); -1 when unreachable.
std::vector<int> HopDistances(const StreetGraph& graph, int source, bool forward);

}  // namespace cred
