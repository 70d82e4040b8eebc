#include "domains/navigation/street_graph.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>

#include "common/check.h"

namespace cred {

namespace {

constexpr double kEarthRadiusMeters = 6371008.8;
constexpr double kPi = 3.14159265358979323846;

bool ValidLatLon(const LatLon& p) {
  return std::isfinite(p.lat) && std::isfinite(p.lon) && std::abs(p.lat) <= 90.0 &&
         std::abs(p.lon) <= 180.0;
}

// Kosaraju on the directed graph given by adjacency lists; returns a
// component label per node. Iterative, so large maps cannot overflow the stack.
std::vector<int> StronglyConnectedComponents(const std::vector<std::vector<int>>& out,
                                             const std::vector<std::vector<int>>& in) {
  const int n = static_cast<int>(out.size());
  std::vector<int> order;
  order.reserve(n);
  std::vector<char> seen(n, 0);
  std::vector<std::pair<int, size_t>> stack;
  for (int root = 0; root < n; ++root) {
    if (seen[root]) continue;
    seen[root] = 1;
    stack.push_back({root, 0});
    while (!stack.empty()) {
      auto& [v, next] = stack.back();
      if (next < out[v].size()) {
        const int w = out[v][next++];
        if (!seen[w]) {
          seen[w] = 1;
          stack.push_back({w, 0});
        }
      } else {
        order.push_back(v);
        stack.pop_back();
      }
    }
  }
  std::vector<int> label(n, -1);
  int count = 0;
  std::vector<int> todo;
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    if (label[*it] >= 0) continue;
    label[*it] = count;
    todo.push_back(*it);
    while (!todo.empty()) {
      const int v = todo.back();
      todo.pop_back();
      for (int w : in[v]) {
        if (label[w] < 0) {
          label[w] = count;
          todo.push_back(w);
        }
      }
    }
    ++count;
  }
  return label;
}

}  // namespace

double HaversineMeters(const LatLon& a, const LatLon& b) {
  const double to_rad = kPi / 180.0;
  const double dlat = (b.lat - a.lat) * to_rad;
  const double dlon = (b.lon - a.lon) * to_rad;
  const double s = std::sin(dlat / 2) * std::sin(dlat / 2) +
                   std::cos(a.lat * to_rad) * std::cos(b.lat * to_rad) * std::sin(dlon / 2) *
                       std::sin(dlon / 2);
  return 2.0 * kEarthRadiusMeters * std::asin(std::min(1.0, std::sqrt(s)));
}

int StreetGraph::FindNode(int64_t id) const {
  auto it = std::lower_bound(nodes.begin(), nodes.end(), id,
                             [](const StreetNode& n, int64_t v) { return n.id < v; });
  if (it == nodes.end() || it->id != id) return -1;
  return static_cast<int>(it - nodes.begin());
}

int StreetGraph::NearestNode(const LatLon& p) const {
  CRED_CHECK_ARG(ValidLatLon(p), "coordinates (" << p.lat << ", " << p.lon
                                                 << ") are not a valid latitude/longitude");
  CRED_CHECK_ARG(!nodes.empty(), "the street graph has no nodes");
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < num_nodes(); ++i) {
    const double d = HaversineMeters(p, nodes[i].position);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

double StreetGraph::TotalLengthMeters() const {
  double total = 0.0;
  for (const StreetSegment& s : segments) total += s.length_m;
  return total;
}

StreetGraph MakeStreetGraph(std::vector<StreetNode> nodes, std::vector<StreetSegment> segments,
                            std::string source, std::string attribution) {
  const int n = static_cast<int>(nodes.size());
  for (const StreetNode& node : nodes) {
    CRED_CHECK_ARG(ValidLatLon(node.position),
                   "node " << node.id << " has invalid coordinates (" << node.position.lat << ", "
                           << node.position.lon << ")");
  }
  std::vector<std::vector<int>> out(n), in(n);
  std::vector<char> usable(segments.size(), 0);
  for (size_t i = 0; i < segments.size(); ++i) {
    const StreetSegment& s = segments[i];
    CRED_CHECK_ARG(s.from >= 0 && s.from < n && s.to >= 0 && s.to < n,
                   "segment " << i << " joins nodes " << s.from << " and " << s.to << " but there are "
                              << n << " nodes");
    CRED_CHECK_ARG(std::isfinite(s.length_m) && s.length_m >= 0.0,
                   "segment " << i << " has length " << s.length_m);
    if (s.from == s.to || !(s.forward || s.backward)) continue;
    usable[i] = 1;
    if (s.forward) {
      out[s.from].push_back(s.to);
      in[s.to].push_back(s.from);
    }
    if (s.backward) {
      out[s.to].push_back(s.from);
      in[s.from].push_back(s.to);
    }
  }
  const std::vector<int> label = StronglyConnectedComponents(out, in);
  // Largest component; ties to the one holding the lowest node id.
  std::vector<int> size(n, 0);
  std::vector<int64_t> lowest_id(n, std::numeric_limits<int64_t>::max());
  for (int v = 0; v < n; ++v) {
    ++size[label[v]];
    lowest_id[label[v]] = std::min(lowest_id[label[v]], nodes[v].id);
  }
  int best = -1;
  for (int c = 0; c < n; ++c) {
    if (size[c] == 0) continue;
    if (best < 0 || size[c] > size[best] || (size[c] == size[best] && lowest_id[c] < lowest_id[best]))
      best = c;
  }
  CRED_CHECK_ARG(best >= 0 && size[best] >= 2,
                 "no two intersections of '" << source << "' are connected by a usable street");

  std::vector<int> kept;
  for (int v = 0; v < n; ++v)
    if (label[v] == best) kept.push_back(v);
  std::sort(kept.begin(), kept.end(), [&](int a, int b) { return nodes[a].id < nodes[b].id; });
  std::vector<int> new_index(n, -1);
  StreetGraph graph;
  graph.source = std::move(source);
  graph.attribution = std::move(attribution);
  for (size_t i = 0; i < kept.size(); ++i) {
    new_index[kept[i]] = static_cast<int>(i);
    if (i > 0)
      CRED_CHECK_ARG(nodes[kept[i]].id != nodes[kept[i - 1]].id,
                     "node id " << nodes[kept[i]].id << " appears twice");
    graph.nodes.push_back(nodes[kept[i]]);
  }
  for (size_t i = 0; i < segments.size(); ++i) {
    if (!usable[i] || new_index[segments[i].from] < 0 || new_index[segments[i].to] < 0) continue;
    StreetSegment s = std::move(segments[i]);
    s.from = new_index[s.from];
    s.to = new_index[s.to];
    graph.segments.push_back(std::move(s));
  }
  // Directed edges grouped by from node, in segment order: a stable numbering
  // the planner's tie-breaking relies on.
  const int m = static_cast<int>(graph.nodes.size());
  std::vector<std::vector<StreetEdge>> by_node(m);
  for (int i = 0; i < static_cast<int>(graph.segments.size()); ++i) {
    const StreetSegment& s = graph.segments[i];
    if (s.forward) by_node[s.from].push_back({s.from, s.to, i, false});
    if (s.backward) by_node[s.to].push_back({s.to, s.from, i, true});
  }
  graph.out_offsets.assign(m + 1, 0);
  for (int v = 0; v < m; ++v) {
    graph.out_offsets[v + 1] = graph.out_offsets[v] + static_cast<int>(by_node[v].size());
    graph.edges.insert(graph.edges.end(), by_node[v].begin(), by_node[v].end());
  }
  return graph;
}

void CheckStreetGraph(const StreetGraph& graph) {
  const int n = graph.num_nodes();
  CRED_CHECK_ARG(n >= 2, "the street graph has " << n << " nodes; at least 2 are needed");
  CRED_CHECK_ARG(static_cast<int>(graph.out_offsets.size()) == n + 1,
                 "out_offsets has " << graph.out_offsets.size() << " entries for " << n << " nodes");
  CRED_CHECK_ARG(graph.out_offsets.front() == 0 && graph.out_offsets.back() == graph.num_edges(),
                 "out_offsets do not span the " << graph.num_edges() << " edges");
  for (int v = 0; v < n; ++v) {
    CRED_CHECK_ARG(ValidLatLon(graph.nodes[v].position), "node " << graph.nodes[v].id
                                                                 << " has invalid coordinates");
    CRED_CHECK_ARG(v == 0 || graph.nodes[v - 1].id < graph.nodes[v].id,
                   "nodes are not sorted by unique id at index " << v);
    CRED_CHECK_ARG(graph.out_offsets[v] <= graph.out_offsets[v + 1],
                   "out_offsets decrease at node " << v);
    for (int e = graph.out_offsets[v]; e < graph.out_offsets[v + 1]; ++e) {
      const StreetEdge& edge = graph.edges[e];
      CRED_CHECK_ARG(edge.from == v && edge.to >= 0 && edge.to < n && edge.segment >= 0 &&
                         edge.segment < static_cast<int>(graph.segments.size()),
                     "edge " << e << " is inconsistent with its node or segment");
      const StreetSegment& s = graph.segments[edge.segment];
      const int a = edge.reversed ? s.to : s.from;
      const int b = edge.reversed ? s.from : s.to;
      CRED_CHECK_ARG(a == edge.from && b == edge.to, "edge " << e << " does not follow segment "
                                                              << edge.segment);
    }
  }
  for (size_t i = 0; i < graph.segments.size(); ++i) {
    const StreetSegment& s = graph.segments[i];
    CRED_CHECK_ARG(std::isfinite(s.length_m) && s.length_m >= 0.0,
                   "segment " << i << " has length " << s.length_m);
    CRED_CHECK_ARG(s.geometry.size() >= 2, "segment " << i << " has fewer than 2 geometry points");
  }
}

std::vector<int> ShortestPathEdges(const StreetGraph& graph, const std::vector<double>& edge_costs,
                                   int from, int to, double* cost) {
  const int n = graph.num_nodes();
  CRED_CHECK_ARG(static_cast<int>(edge_costs.size()) == graph.num_edges(),
                 "got " << edge_costs.size() << " edge costs for " << graph.num_edges() << " edges");
  CRED_CHECK_ARG(from >= 0 && from < n && to >= 0 && to < n,
                 "node indices " << from << ", " << to << " outside [0, " << n << ")");
  for (size_t e = 0; e < edge_costs.size(); ++e)
    CRED_CHECK_ARG(std::isfinite(edge_costs[e]) && edge_costs[e] >= 0.0,
                   "edge " << e << " has cost " << edge_costs[e] << "; Dijkstra needs finite costs >= 0");
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(n, inf);
  std::vector<int> via(n, -1);
  std::vector<char> done(n, 0);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[from] = 0.0;
  queue.push({0.0, from});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (done[v]) continue;
    done[v] = 1;
    if (v == to) break;
    for (int e = graph.out_offsets[v]; e < graph.out_offsets[v + 1]; ++e) {
      const int w = graph.edges[e].to;
      const double nd = d + edge_costs[e];
      // Equal cost: keep the lower edge index, so the path is reproducible
      // (only before w is settled, so zero-length edges cannot form a cycle).
      if (done[w]) continue;
      if (nd < dist[w] || (nd == dist[w] && via[w] > e)) {
        const bool improved = nd < dist[w];
        dist[w] = nd;
        via[w] = e;
        if (improved) queue.push({nd, w});
      }
    }
  }
  CRED_CHECK_ARG(dist[to] < inf, "node " << graph.nodes[to].id << " cannot be reached from node "
                                         << graph.nodes[from].id);
  std::vector<int> path;
  for (int v = to; v != from; v = graph.edges[via[v]].from) path.push_back(via[v]);
  std::reverse(path.begin(), path.end());
  if (cost) *cost = dist[to];
  return path;
}

std::vector<int> HopDistances(const StreetGraph& graph, int source, bool forward) {
  const int n = graph.num_nodes();
  CRED_CHECK_ARG(source >= 0 && source < n, "node index " << source << " outside [0, " << n << ")");
  // Backward search needs incoming edges.
  std::vector<std::vector<int>> in;
  if (!forward) {
    in.resize(n);
    for (const StreetEdge& e : graph.edges) in[e.to].push_back(e.from);
  }
  std::vector<int> hops(n, -1);
  std::vector<int> frontier{source};
  hops[source] = 0;
  for (size_t head = 0; head < frontier.size(); ++head) {
    const int v = frontier[head];
    auto visit = [&](int w) {
      if (hops[w] < 0) {
        hops[w] = hops[v] + 1;
        frontier.push_back(w);
      }
    };
    if (forward) {
      for (int e = graph.out_offsets[v]; e < graph.out_offsets[v + 1]; ++e) visit(graph.edges[e].to);
    } else {
      for (int w : in[v]) visit(w);
    }
  }
  return hops;
}

}  // namespace cred
