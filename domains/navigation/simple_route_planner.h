#pragma once
// The best simple route from a start to a goal on a street graph within a
// length bound, for per-edge rewards of any sign.
//
// A route is simple when it visits no intersection twice, so it drives no
// street segment twice in either direction: the routes a delivery robot
// would drive. With rewards of either sign (a belief sample may reward some
// terrain) this is a longest-path-like problem, NP-hard in general; the
// planner solves it exactly by depth-first branch and bound:
//
// * Only nodes that can lie on a simple start→goal route within the bound
//   are searched: those with shortest length from the start plus shortest
//   length to the goal within the bound, minus dead-end chains (a node with
//   one neighbour other than start and goal cannot be passed through; peeled
//   repeatedly, this removes every dead-end stub).
// * A branch is cut when its remaining length budget cannot reach the goal
//   (shortest length to the goal, ignoring the nodes already visited).
// * A branch is cut when an upper bound on the reward still obtainable does
//   not beat the best route found. The bound is Lagrangian: for λ ≥ 0 with
//   λ·len(e) ≥ r(e) on every edge, any route P from v to the goal with
//   len(P) ≤ b has r(P) = λ·len(P) − Σ(λ·len − r) ≤ λ·b − D_λ(v), where
//   D_λ(v) is the Dijkstra distance from v to the goal with those
//   non-negative edge costs (again ignoring visited nodes). The bound is the
//   minimum over five λ, each one backward Dijkstra per solve.
// * The first incumbent is the best of the shortest-path trees' routes (the
//   shortest-length route and each D_λ's route) that fits the bound. When no
//   edge has positive reward, D_0's route is the best route of any length,
//   so if it fits the bound the search ends at the root.
// * Aspiration: a search that outgrows 2000 search nodes is stopped and
//   rerun against a threshold just below the root's bound instead of the
//   incumbent, lowered by factors of √2 of the bound–incumbent gap until a
//   round finds a route above it (that round's best is then the optimum: it
//   cut only what could not beat it). The optimum is usually much nearer
//   the bound than the first incumbent.
// * Dominance: after searching the subtree below a prefix ending at v, no
//   completion from v within its budget that avoids its visited nodes beats
//   best − reward(prefix). A later prefix ending at v with no more budget,
//   with the same or more visited among the nodes such a completion could
//   touch (straight-line distance from v plus length to the goal within the
//   budget), is cut when its reward plus that gain does not beat the best.
//   Up to 32 such memos a node (subtrees of ≥ 256 search nodes).
//
// Being exact, the search takes time exponential in the worst case, and it
// varies with the rewards by orders of magnitude: microseconds when no edge
// pays, far more when many near-best routes must be ruled out (a grid city
// corner to corner, a loose bound); docs/domain-navigation.md has figures.
//
// Children are tried best bound first; a route replaces the incumbent (or
// the aspiration threshold) only when its reward is higher by more than a
// relative 1e-12, so ties go to the route found first and equal inputs give
// equal routes. All methods are const
// and keep their scratch space local: concurrent calls are safe.

#include <cstdint>
#include <vector>

#include "domains/navigation/street_graph.h"

namespace cred {

class SimpleRoutePlanner {
 public:
  // Throws InvalidArgument on bad node indices, start == goal, a goal that
  // cannot be reached from the start, or max_length_m below the shortest
  // start→goal length (then no route fits; up to a relative 1e-9).
  SimpleRoutePlanner(const StreetGraph& graph, int start, int goal, double max_length_m);

  struct Route {
    std::vector<int> edges;     // edge indices from the start to the goal
    double reward = 0.0;        // sum of the edge rewards
    double length_m = 0.0;
    int64_t expansions = 0;     // search nodes visited (for benchmarks)
  };

  // The maximum-reward simple route of length ≤ max_length_m. edge_rewards
  // has one finite entry per graph edge; an edge of length 0 must not have
  // a positive reward (it would have no finite reward per metre).
  Route Best(const std::vector<double>& edge_rewards) const;

  // The maximum-reward route that begins with `prefix` (edges from the start,
  // itself a simple walk that Continuations allowed step by step): the best
  // completion from the prefix's end that avoids the prefix's nodes and fits
  // the remaining length. Throws InvalidArgument when the prefix has none.
  Route BestCompletion(const std::vector<double>& edge_rewards, const std::vector<int>& prefix) const;

  // The edges out of the end of `prefix` after which some simple route to the
  // goal still fits the bound, in edge order; empty at the goal. Each is
  // checked with an A* search (heuristic: shortest length to the goal) that
  // avoids the prefix's nodes.
  std::vector<int> Continuations(const std::vector<int>& prefix) const;

  int start() const { return start_; }
  int goal() const { return goal_; }
  double max_length_m() const { return max_length_m_; }
  double shortest_length_m() const { return to_goal_m_[start_]; }
  // Intersections the search may visit (see the header comment).
  int num_route_nodes() const { return num_route_nodes_; }

 private:
  struct Prefix;
  Prefix WalkPrefix(const std::vector<int>& prefix) const;
  Route Search(const std::vector<double>& edge_rewards, const Prefix& prefix) const;
  bool CanFinish(int from, const std::vector<char>& visited, double budget_m) const;

  int start_;
  int goal_;
  double max_length_m_;
  double length_slack_m_;            // rounding allowance on the bound
  int num_nodes_;
  int num_route_nodes_ = 0;
  std::vector<int> edge_from_;
  std::vector<int> edge_to_;
  std::vector<double> edge_length_;  // metres
  std::vector<double> to_goal_m_;    // shortest length to the goal; +∞ off the route nodes
  // Edges between route nodes, forward (by tail) and backward (by head), CSR.
  std::vector<int> out_offsets_, out_edges_;
  std::vector<int> in_offsets_, in_edges_;
  std::vector<int> route_nodes_;
  // Planar node positions in metres, scaled so that the distance between two
  // nodes is at most the length of any route between them.
  std::vector<double> node_x_, node_y_;
};

}  // namespace cred
