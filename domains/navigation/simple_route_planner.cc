#include "domains/navigation/simple_route_planner.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <queue>
#include <utility>

#include "common/check.h"

namespace cred {

namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Offsets of the Lagrange multipliers above the smallest admissible one, in
// units of the spread of the edges' rewards per metre. The bound at a search
// node is the minimum over all of them; the best multiplier depends on how
// much budget is left there, so they span two orders of magnitude.
constexpr double kLambdaSteps[] = {0.0, 1.0 / 16, 1.0 / 4, 1.0, 4.0};
constexpr int kNumLambdas = static_cast<int>(std::size(kLambdaSteps));

// Aspiration thresholds, as fractions of the gap between the root's bound and
// the first incumbent below the bound: the search first looks only for routes
// above root bound − fraction × gap, widening by √2 until one is found. The
// optimum is usually within a tenth of the gap of the bound (city, 10,000
// nodes), and the search nodes grow several-fold with each widening, so
// starting narrow costs little and the last, successful round prunes
// against a threshold near the optimum instead of climbing there from the
// first incumbent.
constexpr int kNumAspirations = 12;
constexpr int64_t kPlainSearchNodes = 2000;
constexpr double kFirstAspiration = 1.0 / 64;

// Finished subtrees remembered per node, and the smallest subtree (in search
// nodes) worth remembering. Tuned on the 10,000-node city: fewer slots or
// smaller subtrees cut less per second (recording scans the whole prefix);
// 128 slots cut 4× more search nodes on its hardest case but saved little
// time, as every visit checks every slot of its node.
constexpr int kMemoSlots = 32;
constexpr int64_t kMemoMinSubtree = 256;

using Item = std::pair<double, int>;
using MinQueue = std::priority_queue<Item, std::vector<Item>, std::greater<Item>>;

// Dijkstra toward `target` over the edges in the CSR (offsets, edges) indexed
// by head, with edge_cost(e) >= 0 and tail(e) the node it leaves; fills dist
// and the first edge of the shortest route from each node (-1 at the target).
// Ties keep the lower edge index.
template <typename Cost>
void DijkstraToTarget(int target, const std::vector<int>& in_offsets, const std::vector<int>& in_edges,
                      const std::vector<int>& edge_from, Cost edge_cost, std::vector<double>* dist,
                      std::vector<int>* next) {
  std::fill(dist->begin(), dist->end(), kInfinity);
  std::fill(next->begin(), next->end(), -1);
  std::vector<char> done(dist->size(), 0);
  MinQueue queue;
  (*dist)[target] = 0.0;
  queue.push({0.0, target});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (done[v]) continue;
    done[v] = 1;
    for (int i = in_offsets[v]; i < in_offsets[v + 1]; ++i) {
      const int e = in_edges[i];
      const int u = edge_from[e];
      if (done[u]) continue;
      const double nd = d + edge_cost(e);
      if (nd < (*dist)[u] || (nd == (*dist)[u] && e < (*next)[u])) {
        const bool improved = nd < (*dist)[u];
        (*dist)[u] = nd;
        (*next)[u] = e;
        if (improved) queue.push({nd, u});
      }
    }
  }
}
}  // namespace

// A walk from the start: its nodes marked visited, where it ends, its reward
// is added by the caller, and the length it has left.
struct SimpleRoutePlanner::Prefix {
  std::vector<int> edges;
  std::vector<char> visited;
  int end = 0;
  double budget_m = 0.0;
};

SimpleRoutePlanner::SimpleRoutePlanner(const StreetGraph& graph, int start, int goal, double max_length_m)
    : start_(start), goal_(goal), max_length_m_(max_length_m), num_nodes_(graph.num_nodes()) {
  const int n = num_nodes_;
  CRED_CHECK_ARG(start >= 0 && start < n && goal >= 0 && goal < n,
                 "start " << start << " or goal " << goal << " outside [0, " << n << ")");
  CRED_CHECK_ARG(start != goal, "start and goal are the same node " << graph.nodes[start].id);
  CRED_CHECK_ARG(static_cast<int>(graph.out_offsets.size()) == n + 1,
                 "the graph's out_offsets do not match its " << n << " nodes");
  CRED_CHECK_ARG(std::isfinite(max_length_m) && max_length_m > 0.0,
                 "max_length_m = " << max_length_m << " must be finite and > 0");
  const int m = graph.num_edges();
  edge_from_.resize(m);
  edge_to_.resize(m);
  edge_length_.resize(m);
  for (int e = 0; e < m; ++e) {
    edge_from_[e] = graph.edges[e].from;
    edge_to_[e] = graph.edges[e].to;
    edge_length_[e] = graph.segments[graph.edges[e].segment].length_m;
  }
  std::vector<double> edge_meters = edge_length_;
  std::vector<double> from_start(n), to_goal(n);
  {
    std::vector<int> all_out(m), all_in_offsets(n + 1, 0), all_in(m), out_offsets(n + 1, 0), next(n);
    for (int e = 0; e < m; ++e) ++all_in_offsets[edge_to_[e] + 1];
    for (int v = 0; v < n; ++v) all_in_offsets[v + 1] += all_in_offsets[v];
    std::vector<int> fill(all_in_offsets.begin(), all_in_offsets.end() - 1);
    for (int e = 0; e < m; ++e) all_in[fill[edge_to_[e]]++] = e;
    auto length = [&](int e) { return edge_meters[e]; };
    DijkstraToTarget(goal, all_in_offsets, all_in, edge_from_, length, &to_goal, &next);
    // From the start: the same search on the reversed graph, whose in-edges
    // are the forward out-edges.
    for (int e = 0; e < m; ++e) all_out[e] = e;  // edges are grouped by tail
    DijkstraToTarget(start, graph.out_offsets, all_out, edge_to_, length, &from_start, &next);
  }
  CRED_CHECK_ARG(to_goal[start] < kInfinity,
                 "node " << graph.nodes[goal].id << " cannot be reached from node " << graph.nodes[start].id);
  length_slack_m_ = 1e-9 * to_goal[start];
  CRED_CHECK_ARG(max_length_m_ + length_slack_m_ >= to_goal[start],
                 "max_length_m = " << max_length_m_ << " is below the shortest start->goal length "
                                   << to_goal[start] << " m");

  // Route nodes: inside the length ellipse, then dead-end chains peeled off.
  std::vector<char> keep(n, 0);
  for (int v = 0; v < n; ++v)
    keep[v] = from_start[v] + to_goal[v] <= max_length_m_ + length_slack_m_;
  std::vector<std::vector<int>> neighbours(n);
  for (int e = 0; e < m; ++e) {
    const int a = edge_from_[e], b = edge_to_[e];
    if (!keep[a] || !keep[b]) continue;
    neighbours[a].push_back(b);
    neighbours[b].push_back(a);
  }
  std::vector<int> degree(n, 0);
  std::vector<int> peel;
  for (int v = 0; v < n; ++v) {
    std::sort(neighbours[v].begin(), neighbours[v].end());
    neighbours[v].erase(std::unique(neighbours[v].begin(), neighbours[v].end()), neighbours[v].end());
    degree[v] = static_cast<int>(neighbours[v].size());
    if (keep[v] && degree[v] <= 1 && v != start && v != goal) peel.push_back(v);
  }
  while (!peel.empty()) {
    const int v = peel.back();
    peel.pop_back();
    if (!keep[v]) continue;
    keep[v] = 0;
    for (int u : neighbours[v])
      if (keep[u] && --degree[u] <= 1 && u != start && u != goal) peel.push_back(u);
  }

  out_offsets_.assign(n + 1, 0);
  in_offsets_.assign(n + 1, 0);
  std::vector<int> kept_edges;
  for (int e = 0; e < m; ++e) {
    if (!keep[edge_from_[e]] || !keep[edge_to_[e]]) continue;
    kept_edges.push_back(e);
    ++out_offsets_[edge_from_[e] + 1];
    ++in_offsets_[edge_to_[e] + 1];
  }
  for (int v = 0; v < n; ++v) {
    out_offsets_[v + 1] += out_offsets_[v];
    in_offsets_[v + 1] += in_offsets_[v];
  }
  out_edges_.resize(kept_edges.size());
  in_edges_.resize(kept_edges.size());
  std::vector<int> out_fill(out_offsets_.begin(), out_offsets_.end() - 1);
  std::vector<int> in_fill(in_offsets_.begin(), in_offsets_.end() - 1);
  for (int e : kept_edges) {  // increasing e: each node's lists stay in edge order
    out_edges_[out_fill[edge_from_[e]]++] = e;
    in_edges_[in_fill[edge_to_[e]]++] = e;
  }
  for (int v = 0; v < n; ++v)
    if (keep[v]) route_nodes_.push_back(v);
  num_route_nodes_ = static_cast<int>(route_nodes_.size());

  // Planar coordinates (equirectangular about the route nodes' mean latitude)
  // scaled so that no edge is shorter than the straight line between its
  // ends: then no route is shorter than the line between any two of its nodes.
  {
    double mean_lat = 0.0;
    for (int v : route_nodes_) mean_lat += graph.nodes[v].position.lat;
    mean_lat /= std::max(1, num_route_nodes_);
    constexpr double kRadiansToMetres = 6371000.0 * 3.14159265358979323846 / 180.0;
    const double cos_lat = std::cos(mean_lat * 3.14159265358979323846 / 180.0);
    node_x_.assign(n, 0.0);
    node_y_.assign(n, 0.0);
    for (int v : route_nodes_) {
      node_x_[v] = graph.nodes[v].position.lon * kRadiansToMetres * cos_lat;
      node_y_[v] = graph.nodes[v].position.lat * kRadiansToMetres;
    }
    double scale = 1.0;
    for (int e : kept_edges) {
      const double line = std::hypot(node_x_[edge_from_[e]] - node_x_[edge_to_[e]],
                                     node_y_[edge_from_[e]] - node_y_[edge_to_[e]]);
      if (line > 0.0) scale = std::min(scale, edge_length_[e] / line);
    }
    scale *= 1.0 - 1e-9;  // rounding in the sums along a route
    for (int v : route_nodes_) {
      node_x_[v] *= scale;
      node_y_[v] *= scale;
    }
  }

  // Shortest length to the goal within the route nodes (the peeling cannot
  // lengthen it: a shortest route is simple, so it uses no dead-end chain).
  std::vector<int> next(n);
  to_goal_m_.resize(n);
  DijkstraToTarget(goal, in_offsets_, in_edges_, edge_from_, [&](int e) { return edge_length_[e]; },
                   &to_goal_m_, &next);
}

SimpleRoutePlanner::Prefix SimpleRoutePlanner::WalkPrefix(const std::vector<int>& prefix) const {
  Prefix p;
  p.edges = prefix;
  p.visited.assign(num_nodes_, 0);
  p.end = start_;
  p.visited[start_] = 1;
  p.budget_m = max_length_m_ + length_slack_m_;
  for (int e : prefix) {
    CRED_CHECK_ARG(e >= 0 && e < static_cast<int>(edge_from_.size()) && edge_from_[e] == p.end,
                   "edge " << e << " does not continue the route at node index " << p.end);
    CRED_CHECK_ARG(p.end != goal_, "the route continues past the goal");
    p.end = edge_to_[e];
    CRED_CHECK_ARG(!p.visited[p.end], "the route visits node index " << p.end << " twice");
    p.visited[p.end] = 1;
    p.budget_m -= edge_length_[e];
  }
  return p;
}

bool SimpleRoutePlanner::CanFinish(int from, const std::vector<char>& visited, double budget_m) const {
  if (!(to_goal_m_[from] <= budget_m)) return false;
  if (from == goal_) return true;
  // A* toward the goal with the static shortest length as heuristic (it is
  // consistent, so a node's first pop is final); visited nodes are walls.
  std::vector<double> g(num_nodes_, kInfinity);
  std::vector<char> closed(num_nodes_, 0);
  MinQueue queue;
  g[from] = 0.0;
  queue.push({to_goal_m_[from], from});
  while (!queue.empty()) {
    const auto [f, v] = queue.top();
    queue.pop();
    if (f > budget_m) return false;
    if (v == goal_) return true;
    if (closed[v]) continue;
    closed[v] = 1;
    for (int i = out_offsets_[v]; i < out_offsets_[v + 1]; ++i) {
      const int e = out_edges_[i];
      const int u = edge_to_[e];
      if (visited[u] || closed[u]) continue;
      const double nd = g[v] + edge_length_[e];
      if (nd < g[u]) {
        g[u] = nd;
        queue.push({nd + to_goal_m_[u], u});
      }
    }
  }
  return false;
}

std::vector<int> SimpleRoutePlanner::Continuations(const std::vector<int>& prefix) const {
  Prefix p = WalkPrefix(prefix);
  std::vector<int> result;
  if (p.end == goal_) return result;
  for (int i = out_offsets_[p.end]; i < out_offsets_[p.end + 1]; ++i) {
    const int e = out_edges_[i];
    const int u = edge_to_[e];
    if (p.visited[u]) continue;
    p.visited[u] = 1;  // the A* starts at u and must not come back through it
    if (CanFinish(u, p.visited, p.budget_m - edge_length_[e])) result.push_back(e);
    p.visited[u] = 0;
  }
  return result;
}

SimpleRoutePlanner::Route SimpleRoutePlanner::Best(const std::vector<double>& edge_rewards) const {
  return Search(edge_rewards, WalkPrefix({}));
}

SimpleRoutePlanner::Route SimpleRoutePlanner::BestCompletion(const std::vector<double>& edge_rewards,
                                                             const std::vector<int>& prefix) const {
  return Search(edge_rewards, WalkPrefix(prefix));
}

SimpleRoutePlanner::Route SimpleRoutePlanner::Search(const std::vector<double>& edge_rewards,
                                                     const Prefix& prefix) const {
  CRED_CHECK_ARG(edge_rewards.size() == edge_to_.size(),
                 "got " << edge_rewards.size() << " edge rewards for " << edge_to_.size() << " edges");
  // The smallest admissible multiplier: λ·len(e) ≥ r(e) on every route edge.
  double rate_max = -kInfinity, rate_min = kInfinity, reward_scale = 0.0;
  for (size_t e = 0; e < edge_rewards.size(); ++e) {
    const double r = edge_rewards[e];
    CRED_CHECK_ARG(std::isfinite(r), "edge reward " << e << " is " << r);
    CRED_CHECK_ARG(edge_length_[e] > 0.0 || r <= 0.0,
                   "edge " << e << " has length 0 and a positive reward " << r);
    if (edge_length_[e] <= 0.0) continue;
    const double rate = r / edge_length_[e];
    rate_max = std::max(rate_max, rate);
    rate_min = std::min(rate_min, rate);
    reward_scale = std::max(reward_scale, std::abs(rate));
  }
  if (!(rate_max >= rate_min)) rate_max = rate_min = 0.0;  // no edge of positive length
  const double lambda0 = std::max(rate_max, 0.0);
  const double spread = rate_max - rate_min > 0.0 ? rate_max - rate_min : std::max(reward_scale, 1.0);
  // Relative tolerance of "better", so float rounding in sums cannot make
  // ties non-deterministic or cut the optimum.
  const double tolerance = 1e-12 * (1.0 + reward_scale * max_length_m_);

  const int n = num_nodes_;
  std::vector<double> lambda(kNumLambdas);
  std::vector<double> cost_to_goal(static_cast<size_t>(n) * kNumLambdas);  // D_λ, node-major
  std::vector<std::vector<int>> next(kNumLambdas + 1, std::vector<int>(n));
  {
    std::vector<double> dist(n);
    for (int j = 0; j < kNumLambdas; ++j) {
      lambda[j] = lambda0 + kLambdaSteps[j] * spread;
      const double l = lambda[j];
      DijkstraToTarget(goal_, in_offsets_, in_edges_, edge_from_,
                       [&](int e) { return std::max(0.0, l * edge_length_[e] - edge_rewards[e]); }, &dist,
                       &next[j]);
      for (int v : route_nodes_) cost_to_goal[static_cast<size_t>(v) * kNumLambdas + j] = dist[v];
    }
    DijkstraToTarget(goal_, in_offsets_, in_edges_, edge_from_, [&](int e) { return edge_length_[e]; },
                     &dist, &next[kNumLambdas]);
  }
  const double* d = cost_to_goal.data();
  auto upper_bound = [&](int v, double budget) {
    double best = kInfinity;
    for (int j = 0; j < kNumLambdas; ++j)
      best = std::min(best, lambda[j] * budget - d[static_cast<size_t>(v) * kNumLambdas + j]);
    return best;
  };

  std::vector<char> visited = prefix.visited;
  CRED_CHECK_ARG(prefix.end == goal_ || to_goal_m_[prefix.end] <= prefix.budget_m,
                 "the route's first " << prefix.edges.size() << " edges leave no way to the goal");
  Route best;
  double best_reward = -kInfinity;
  // Incumbent: the best tree route that avoids the prefix and fits.
  for (int j = 0; j <= kNumLambdas; ++j) {
    std::vector<int> edges;
    double reward = 0.0, length = 0.0;
    bool ok = true;
    for (int v = prefix.end; v != goal_ && ok;) {
      const int e = next[j][v];
      ok = e >= 0 && !visited[edge_to_[e]];
      if (!ok) break;
      edges.push_back(e);
      reward += edge_rewards[e];
      length += edge_length_[e];
      v = edge_to_[e];
      visited[v] = 1;
    }
    for (int e : edges) visited[edge_to_[e]] = 0;
    if (ok && length <= prefix.budget_m && reward > best_reward + tolerance) {
      best_reward = reward;
      best.edges = std::move(edges);
    }
  }

  // Depth-first branch and bound (see the header), recursive: a route has at
  // most num_route_nodes() steps.
  struct Child {
    double bound;
    int edge;
  };
  struct Dfs {
    const SimpleRoutePlanner& planner;
    const std::vector<double>& edge_rewards;
    const decltype(upper_bound)& bound_to_goal;
    const double tolerance;
    std::vector<char>& visited;
    Route& best;
    double& best_reward;
    std::vector<int> path;
    std::vector<Child> children;  // a stack: each level's children after its parent's
    int64_t expansions = 0;
    int64_t limit = std::numeric_limits<int64_t>::max();  // search nodes; beyond it the search stops
    // Finished subtrees (see Remember), up to kMemoSlots a node, the oldest
    // replaced first: in a grid many prefixes reach the same node with the
    // same recent nodes, and their completions are the same searches.
    struct Memo {
      double budget = 0.0;
      double gain = 0.0;
      std::vector<int> relevant;  // visited nodes a completion could have touched
    };
    std::vector<std::vector<Memo>> memo;  // by node; allocated on the first Remember
    std::vector<int> memo_next;           // the slot each full node overwrites next

    // Visited nodes that some completion from v within `budget` could touch:
    // those whose straight-line distance from v plus shortest length to the
    // goal fits the budget.
    bool Relevant(int v, int x, double budget) const {
      const double reach = budget - planner.to_goal_m_[x];
      const double dx = planner.node_x_[v] - planner.node_x_[x], dy = planner.node_y_[v] - planner.node_y_[x];
      return reach >= 0.0 && dx * dx + dy * dy <= reach * reach;
    }

    // After v's subtree: no completion from v that avoids the visited nodes
    // and fits the budget gains more than best_reward − reward (beyond the
    // tolerance), since each was either searched or cut against a best no
    // higher than now. A later prefix ending at v with no more budget and
    // every such node visited has only such completions (Dominated).
    void Remember(int v, double budget, double reward) {
      if (memo.empty()) {
        memo.resize(planner.num_nodes_);
        memo_next.assign(planner.num_nodes_, 0);
      }
      std::vector<Memo>& slots = memo[v];
      Memo* slot;
      if (static_cast<int>(slots.size()) < kMemoSlots) {
        slot = &slots.emplace_back();
      } else {
        slot = &slots[memo_next[v]];
        memo_next[v] = (memo_next[v] + 1) % kMemoSlots;
      }
      Memo& m = *slot;
      m.budget = budget;
      m.gain = best_reward - reward;
      m.relevant.clear();
      // Latest first: a later prefix most likely differs in its recent nodes.
      for (auto e = path.rbegin(); e != path.rend(); ++e) {
        const int x = planner.edge_to_[*e];
        if (x != v && Relevant(v, x, budget)) m.relevant.push_back(x);
      }
      if (Relevant(v, planner.start_, budget)) m.relevant.push_back(planner.start_);
    }

    bool Dominated(int v, double budget, double reward) const {
      if (memo.empty()) return false;
      for (const Memo& m : memo[v]) {
        if (!(budget <= m.budget) || reward + m.gain > best_reward) continue;
        if (std::all_of(m.relevant.begin(), m.relevant.end(), [&](int x) { return visited[x] != 0; }))
          return true;
      }
      return false;
    }

    void Visit(int v, double budget, double reward) {
      ++expansions;
      if (v == planner.goal_) {
        if (reward > best_reward + tolerance) {
          best_reward = reward;
          best.edges = path;
        }
        return;
      }
      if (Dominated(v, budget, reward)) return;
      const int64_t expansions_before = expansions;
      const size_t first = children.size();
      for (int i = planner.out_offsets_[v]; i < planner.out_offsets_[v + 1]; ++i) {
        const int e = planner.out_edges_[i];
        const int u = planner.edge_to_[e];
        if (visited[u]) continue;
        const double left = budget - planner.edge_length_[e];
        if (!(planner.to_goal_m_[u] <= left)) continue;
        const double bound = reward + edge_rewards[e] + (u == planner.goal_ ? 0.0 : bound_to_goal(u, left));
        if (bound <= best_reward + tolerance) continue;
        children.push_back({bound, e});
      }
      std::sort(children.begin() + first, children.end(), [](const Child& a, const Child& b) {
        return a.bound > b.bound || (a.bound == b.bound && a.edge < b.edge);
      });
      for (size_t c = first; c < children.size() && expansions <= limit; ++c) {
        if (children[c].bound <= best_reward + tolerance) break;  // sorted: the rest cannot beat it
        const int e = children[c].edge;
        const int u = planner.edge_to_[e];
        visited[u] = 1;
        path.push_back(e);
        Visit(u, budget - planner.edge_length_[e], reward + edge_rewards[e]);
        path.pop_back();
        visited[u] = 0;
      }
      children.resize(first);
      if (expansions <= limit && expansions - expansions_before >= kMemoMinSubtree) Remember(v, budget, reward);
    }
  };
  double prefix_reward = 0.0;
  for (int e : prefix.edges) prefix_reward += edge_rewards[e];
  if (!best.edges.empty() || prefix.end == goal_) {
    best.edges.insert(best.edges.begin(), prefix.edges.begin(), prefix.edges.end());
  }
  best_reward += prefix_reward;
  // Most searches are small: first the plain search, stopped after
  // kPlainSearchNodes; if it stops, aspiration rounds (see kNumAspirations)
  // from the best route it found. A round that finds a route above its
  // threshold has cut only branches that cannot beat that route, so its best
  // is the optimum; a round that finds none proves the optimum is at most the
  // threshold. The last round is the plain search.
  const double root_bound =
      prefix.end == goal_ ? prefix_reward : prefix_reward + upper_bound(prefix.end, prefix.budget_m);
  int64_t expansions = 0;
  {
    Dfs dfs{*this, edge_rewards, upper_bound, tolerance, visited, best, best_reward, prefix.edges, {}, 0,
            kPlainSearchNodes, {}, {}};
    dfs.Visit(prefix.end, prefix.budget_m, prefix_reward);
    expansions = dfs.expansions;
  }
  const bool stopped = expansions > kPlainSearchNodes;
  const double gap = root_bound - best_reward;
  double fraction = kFirstAspiration;
  for (int round = 0; stopped && round <= kNumAspirations; ++round, fraction *= std::sqrt(2.0)) {
    const bool last = round == kNumAspirations || !(gap > tolerance && gap < kInfinity);
    const double threshold = last ? best_reward : root_bound - fraction * gap;
    if (!last && threshold <= best_reward) continue;
    Route found;
    double found_reward = threshold;
    Dfs dfs{*this, edge_rewards, upper_bound, tolerance, visited, found, found_reward, prefix.edges, {}, 0,
            std::numeric_limits<int64_t>::max(), {}, {}};
    dfs.Visit(prefix.end, prefix.budget_m, prefix_reward);
    expansions += dfs.expansions;
    if (found_reward > threshold) {
      best_reward = found_reward;
      best.edges = std::move(found.edges);
      break;
    }
    if (last) break;
  }
  CRED_CHECK_ARG(best_reward > -kInfinity,
                 "no simple route to the goal continues the route's first " << prefix.edges.size() << " edges");
  best.reward = 0.0;
  best.length_m = 0.0;
  for (int e : best.edges) {
    best.reward += edge_rewards[e];
    best.length_m += edge_length_[e];
  }
  best.expansions = expansions;
  return best;
}

}  // namespace cred
