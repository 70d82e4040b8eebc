#include "domains/navigation/value_iteration.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.h"

namespace cred {

namespace {
constexpr double kMinusInfinity = -std::numeric_limits<double>::infinity();
constexpr size_t kMaxPolicyBytes = size_t{1} << 30;
// Two per-step tables of int64 are sized by H before the policy table's own
// limit applies; a million steps (16 MB) is far beyond any street walk.
constexpr int kMaxHorizon = 1000000;
}  // namespace

ValueIterationPlanner::ValueIterationPlanner(const StreetGraph& graph, int start, int goal,
                                             const Options& options)
    : start_(start), goal_(goal), horizon_(options.horizon), gamma_(options.gamma) {
  const int n = graph.num_nodes();
  CRED_CHECK_ARG(start >= 0 && start < n && goal >= 0 && goal < n,
                 "start " << start << " or goal " << goal << " outside [0, " << n << ")");
  CRED_CHECK_ARG(start != goal, "start and goal are the same node " << graph.nodes[start].id);
  CRED_CHECK_ARG(std::isfinite(gamma_) && gamma_ > 0.0 && gamma_ <= 1.0,
                 "gamma = " << gamma_ << " is outside (0, 1]");
  CRED_CHECK_ARG(horizon_ >= 1 && horizon_ <= kMaxHorizon,
                 "horizon = " << horizon_ << " is outside [1, " << kMaxHorizon << "]");
  CRED_CHECK_ARG(static_cast<int>(graph.out_offsets.size()) == n + 1,
                 "the graph's out_offsets do not match its " << n << " nodes");
  out_offsets_ = graph.out_offsets;
  edge_to_.reserve(graph.edges.size());
  for (const StreetEdge& e : graph.edges) edge_to_.push_back(e.to);
  for (int v = 0; v < n; ++v)
    CRED_CHECK_ARG(out_offsets_[v + 1] - out_offsets_[v] <= 255,
                   "node " << graph.nodes[v].id << " has more than 255 outgoing streets");

  hops_to_goal_ = HopDistances(graph, goal, /*forward=*/false);
  const std::vector<int> hops_from_start = HopDistances(graph, start, /*forward=*/true);
  first_.assign(n, 1);
  last_.assign(n, 0);
  policy_offset_.assign(n, 0);
  std::vector<int64_t> count(static_cast<size_t>(horizon_) + 2, 0);
  for (int s = 0; s < n; ++s) {
    if (s == goal || hops_to_goal_[s] < 0 || hops_from_start[s] < 0) continue;
    first_[s] = std::max(1, hops_to_goal_[s]);
    last_[s] = horizon_ - hops_from_start[s];
    if (first_[s] > last_[s]) continue;
    policy_offset_[s] = static_cast<int64_t>(policy_size_);
    policy_size_ += static_cast<size_t>(last_[s] - first_[s] + 1);
    CRED_CHECK_ARG(policy_size_ <= kMaxPolicyBytes,
                   "horizon " << horizon_ << " needs a policy table over 1 GB on " << n
                              << " nodes; lower the horizon");
    ++count[first_[s]];
    --count[last_[s] + 1];
  }
  live_offsets_.assign(static_cast<size_t>(horizon_) + 2, 0);
  int64_t live = 0;
  for (int h = 1; h <= horizon_; ++h) {
    live += count[h];
    live_offsets_[h + 1] = live_offsets_[h] + live;
  }
  live_states_.resize(static_cast<size_t>(live_offsets_[horizon_ + 1]));
  std::vector<int64_t> fill(live_offsets_.begin(), live_offsets_.end());
  for (int s = 0; s < n; ++s)
    for (int h = first_[s]; h <= last_[s]; ++h) live_states_[fill[h]++] = s;
}

ValueIterationPlanner::Policy ValueIterationPlanner::Solve(const std::vector<double>& edge_rewards) const {
  CRED_CHECK_ARG(edge_rewards.size() == edge_to_.size(),
                 "got " << edge_rewards.size() << " edge rewards for " << edge_to_.size() << " edges");
  for (size_t e = 0; e < edge_rewards.size(); ++e)
    CRED_CHECK_ARG(std::isfinite(edge_rewards[e]), "edge reward " << e << " is " << edge_rewards[e]);
  const int n = static_cast<int>(first_.size());
  Policy policy;
  policy.action.resize(policy_size_);
  // Two value vectors suffice: a sweep reads only the previous one, and the
  // pruning guarantees every entry it reads was written by that sweep or is
  // still the initial −∞ (see header).
  std::vector<double> previous(n, kMinusInfinity), current(n, kMinusInfinity);
  previous[goal_] = current[goal_] = 0.0;
  const double* reward = edge_rewards.data();
  const int* to = edge_to_.data();
  for (int h = 1; h <= horizon_; ++h) {
    for (int64_t i = live_offsets_[h]; i < live_offsets_[h + 1]; ++i) {
      const int s = live_states_[i];
      const int begin = out_offsets_[s];
      const int end = out_offsets_[s + 1];
      double best = kMinusInfinity;
      int best_local = 0;
      for (int e = begin; e < end; ++e) {
        const double value = reward[e] + gamma_ * previous[to[e]];
        if (value > best) {  // strict: ties keep the lowest edge index
          best = value;
          best_local = e - begin;
        }
      }
      current[s] = best;
      policy.action[policy_offset_[s] + (h - first_[s])] = static_cast<uint8_t>(best_local);
    }
    previous.swap(current);
  }
  policy.start_value = previous[start_];
  return policy;
}

int ValueIterationPlanner::BestEdge(const Policy& policy, int node, int steps_left) const {
  CRED_CHECK_ARG(node >= 0 && node < static_cast<int>(first_.size()),
                 "node index " << node << " outside [0, " << first_.size() << ")");
  CRED_CHECK_ARG(policy.action.size() == policy_size_, "the policy was not made by this planner");
  if (node == goal_ || steps_left < first_[node] || steps_left > last_[node]) return -1;
  return out_offsets_[node] + policy.action[policy_offset_[node] + (steps_left - first_[node])];
}

ValueIterationPlanner::Route ValueIterationPlanner::GreedyRoute(const Policy& policy) const {
  Route route;
  int node = start_;
  for (int steps_left = horizon_; steps_left > 0 && node != goal_; --steps_left) {
    const int e = BestEdge(policy, node, steps_left);
    if (e < 0) break;
    route.edges.push_back(e);
    node = edge_to_[e];
  }
  route.reached_goal = node == goal_;
  return route;
}

}  // namespace cred
