#pragma once
// Query generation: one round's choice of environment θ and trajectory pair
// (ξ_A, ξ_B), for every method of the paper. CRED is the bilevel problem
//   max_θ max_(ξA,ξB) F(ξA, ξB; θ)
// with the outer max by Bayesian optimisation over Θ and the inner max by
// counterfactual reasoning: plan for M diverse belief samples and take the
// most informative pair. The other methods swap one of the two strategies
// (common/method.h). The same code serves the pipeline's designer and the
// experiment tool; planning goes through a PlanningBackend.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/bayesian_optimization.h"
#include "common/belief.h"
#include "common/method.h"
#include "common/planning_backend.h"
#include "common/domain.h"

namespace cred {

struct Query {
  Method method = Method::kCred;
  Eigen::VectorXd theta;
  Trajectory a;
  Trajectory b;
  double info_gain = 0.0;          // bits, under the belief the query was made for
  int environments_evaluated = 0;  // environments θ whose candidates were scored
  int trajectories_generated = 0;  // candidate trajectories scored this round
  // Candidates of the query's environment with distinct features (the pair
  // came from these; trajectories with equal features count once).
  int distinct_candidates = 0;
  // Counterfactual weights added because the M plans were too alike to give
  // an informative pair (0 when they were not; see Options::min_info_gain).
  int widening_weights = 0;
  double generation_ms = 0.0;      // wall time of Generate()
  double planning_ms = 0.0;        // of which spent waiting for the planning backend
};

class QueryGenerator {
 public:
  struct Options {
    Method method = Method::kCred;
    // Weights drawn from the belief (N) and the diverse subset planned for (M).
    int num_candidate_weights = 100;
    int num_diverse_weights = 10;
    // Environments evaluated per round by BO (init points included) and by
    // domain randomisation; fixed-environment methods with random
    // trajectories spend the same budget (environment_evaluations × M
    // trajectories) in the one environment.
    int environment_evaluations = 30;
    double epsilon = 0.25;  // MBP's ε-greedy exploration
    double beta = 1.0;      // the likelihood's β used to score information gain
    // Counterfactual methods (CRED, CR, CR-DR): when the M plans collapse —
    // the best environment has fewer than M/2 distinct candidates, or no pair
    // of the round reaches min_info_gain bits, as happens once the belief is
    // concentrated — plan in that environment for more weights, in up to
    // widening_steps steps of M: the next most diverse belief samples, then the M diverse
    // samples pushed apart by noise of σ = 0.1, 0.3 and 1 (a widened belief),
    // until neither holds. The pairs are still scored under the belief.
    double min_info_gain = 1e-3;
    int widening_steps = 4;  // 0: never widen; at most 4
    // Environments Bayesian optimisation proposes per step after its initial
    // points, planned together (BayesianOptimizer::SuggestBatch, the kriging
    // believer): q × M plans at once keep q times more planner workers busy.
    // 1 is the paper's sequential BO.
    int bo_batch = 1;
    uint64_t seed = 0;
    BayesianOptimizer::Options bayesian_optimization;  // seed overridden per round
  };

  // The domain and backend must outlive the generator.
  QueryGenerator(const Domain& domain, PlanningBackend& backend, Options options);

  // The query for `round` (1-based) given the current belief. Deterministic
  // for (options.seed, round, belief). Throws InvalidArgument on a belief of
  // the wrong dimension, std::runtime_error when no environment yields two
  // candidate trajectories with different features. No method asks a pair
  // whose features are equal (it could teach nothing). Pairs whose
  // trajectories both reach the goal are preferred; others are asked only
  // when no environment has such a pair.
  Query Generate(const Belief& belief, int round);

  // Runs this generator's Bayesian optimisation once, with its budget, batch
  // size and options, on a stand-in objective and without planning: the
  // first round then finds the pool's threads started and its buffers (the
  // acquisition's 10,000 candidates, their GP predictions and beliefs)
  // mapped. On the 2-core VMs of docs/scaling.md a page fault costs about
  // 8 µs, and the first round's BO used to take 7–16 ms longer than the
  // others for them. Changes no query; methods without BO return at once.
  void WarmUp() const;

  const Options& options() const { return options_; }

 private:
  struct Scored {
    double info_gain = -1.0;
    int a = -1, b = -1;
    int distinct = 0;  // usable candidates with distinct features
  };
  // Scores every pair of `candidates` with different features under the
  // belief; trajectories that missed the goal are excluded unless
  // `allow_unfinished`.
  Scored BestPair(const std::vector<Trajectory>& candidates, const Belief& belief,
                  bool allow_unfinished) const;
  // The plan job of one environment for this method.
  PlanJob JobFor(const Eigen::VectorXd& theta, const Eigen::MatrixXd& weights,
                 const Belief& belief, uint64_t seed) const;
  // Candidate trajectories for each θ, through the backend.
  std::vector<std::vector<Trajectory>> Candidates(const std::vector<Eigen::VectorXd>& thetas,
                                                  const Eigen::MatrixXd& weights,
                                                  const Belief& belief, uint64_t seed,
                                                  double* planning_ms);
  // The same with the plan seed of each θ given (seeds[i] for thetas[i]).
  std::vector<std::vector<Trajectory>> Candidates(const std::vector<Eigen::VectorXd>& thetas,
                                                  const Eigen::MatrixXd& weights,
                                                  const Belief& belief,
                                                  const std::vector<uint64_t>& seeds,
                                                  double* planning_ms);

  const Domain& domain_;
  PlanningBackend& backend_;
  Options options_;
  // RR's pre-generated rollouts in the fixed environment, made on first use.
  std::optional<std::vector<Trajectory>> rr_pool_;
};

// The default batch size for `workers` planner workers: the smallest q of
// at least kMinDefaultBoBatch and at least W (up to kMaxDefaultBoBatch)
// whose q × M plans share evenly among the W workers (W divides q × M), or
// kMaxDefaultBoBatch when no q up to it does; never more than the
// environments evaluated. With M = 10: 8 for 1, 2, 4, 5 or 8 workers, 9 for 3
// or 6, 10 for 10, 16 for 16 and 32. The floor: a step of few short plans is
// bound by its message round trip and the GP fit of its first point. At
// least W: each step gives every worker M plans or more, so fewer steps pay
// the designer's work that cannot overlap the plans (at W = 16 with 20 ms
// plans, q = 16 gave efficiency 0.885 against q = 8's 0.858). Batches of 8
// and 16 kept CRED's accuracy on navigation and tabletop (docs/scaling.md).
// cred run's and cred study's default; cred-experiment keeps the paper's
// q = 1.
constexpr int kMinDefaultBoBatch = 8;
constexpr int kMaxDefaultBoBatch = 16;
int BoBatchForWorkers(int workers, const QueryGenerator::Options& options);

// The default number of random initial environments for `workers` planner
// workers: BO's init_points (5), or more where the plan steps those need
// anyway have room: the most environments whose M plans fit in the
// ceil(init_points × M / W) steps of W plans that init_points environments
// take, never more than the environments evaluated. The extra random points
// cost no time: they plan on workers that would otherwise wait for the
// step's last plans. With M = 10: 5 for 1 to 11 workers, 6 for 12, 15, 16 and
// 32, 7 for 24. At W = 16 a round of 30 environments then takes 4 + 10 + 5 plan
// steps (6, 16 and 8 environments) instead of 4 + 10 + 6 (5, 16 and 9).
// cred run's and cred study's default; cred-experiment keeps 5.
int BoInitPointsForWorkers(int workers, const QueryGenerator::Options& options);

}  // namespace cred
