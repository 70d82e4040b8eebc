#pragma once
// Finite-horizon value iteration toward one goal on a street graph.
// States are intersections, actions the outgoing edges, the reward of an
// action its edge reward, the goal absorbing with value 0. V_0 is 0 at the
// goal and −∞ elsewhere (the delivery must arrive), and
//   V_h(s) = max_e [ r(e) + γ·V_{h−1}(to(e)) ],  h = 1..H,
// so every reward — also one that pays for driving in circles — has a
// well-defined best walk that reaches the goal within H steps.
//
// Exact pruning: with h steps left the walk can only be at a state s with
// hops_from_start(s) ≤ H − h, and V_h(s) is finite only when
// hops_to_goal(s) ≤ h. Each sweep visits just those states; everything else
// is never read. The pruning depends only on the graph, start, goal and H, so
// it is computed once at construction.

#include <cstdint>
#include <vector>

#include "domains/navigation/street_graph.h"

namespace cred {

class ValueIterationPlanner {
 public:
  struct Options {
    double gamma = 1.0;  // discount in (0, 1]
    int horizon = 0;     // H >= 1: the most steps a walk may take
  };

  // The result of one solve: the best action for every (state, steps left)
  // pair a walk from the start can meet.
  struct Policy {
    std::vector<uint8_t> action;  // local out-edge index, packed per state
    double start_value = 0.0;     // V_H(start); −∞ when the goal is out of reach
  };

  struct Route {
    std::vector<int> edges;    // edge indices, in order
    bool reached_goal = false;
  };

  // Throws InvalidArgument on bad node indices, start == goal, γ outside
  // (0, 1], H < 1, a node with more than 255 outgoing edges, or a policy table
  // that would exceed 1 GB.
  ValueIterationPlanner(const StreetGraph& graph, int start, int goal, const Options& options);

  // Runs the H sweeps for per-edge rewards (one per graph edge, finite).
  // Pure: scratch buffers are local, so concurrent calls are safe.
  Policy Solve(const std::vector<double>& edge_rewards) const;

  // The best edge from `node` with `steps_left` steps to go; ties go to the
  // lowest edge index. -1 at the goal, or when the goal is more than
  // steps_left hops away, or the state is not reachable from the start with
  // that many steps left.
  int BestEdge(const Policy& policy, int node, int steps_left) const;

  // Follows the policy greedily from the start for at most H steps.
  Route GreedyRoute(const Policy& policy) const;

  int start() const { return start_; }
  int goal() const { return goal_; }
  int horizon() const { return horizon_; }
  double gamma() const { return gamma_; }
  // Fewest hops from node to the goal; -1 when it cannot get there.
  int hops_to_goal(int node) const { return hops_to_goal_[node]; }
  // Number of (state, steps left) pairs in a policy.
  size_t policy_size() const { return policy_size_; }

 private:
  int start_;
  int goal_;
  int horizon_;
  double gamma_;
  std::vector<int> out_offsets_;
  std::vector<int> edge_to_;
  std::vector<int> hops_to_goal_;
  // State s is live for steps_left in [first_[s], last_[s]] (empty when
  // first_ > last_); its actions sit at policy_offset_[s] + steps_left − first_[s].
  std::vector<int> first_;
  std::vector<int> last_;
  std::vector<int64_t> policy_offset_;
  size_t policy_size_ = 0;
  // live_states_[live_offsets_[h] .. live_offsets_[h+1]) are the states swept at h.
  std::vector<int64_t> live_offsets_;
  std::vector<int> live_states_;
};

}  // namespace cred
