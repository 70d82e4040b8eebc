#include "common/query_generator.h"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <stdexcept>

#include "common/check.h"
#include "common/diversity.h"
#include "common/information_gain.h"
#include "common/parallel_for.h"
#include "common/seed.h"

namespace cred {
namespace {

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

Eigen::VectorXd UniformTheta(const ParameterSpace& space, std::mt19937_64& rng) {
  Eigen::VectorXd theta(space.dim());
  for (int i = 0; i < space.dim(); ++i) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    theta[i] = space.lower[i] + u * (space.upper[i] - space.lower[i]);
  }
  return theta;
}

// Features equal to within rounding (relative to their size) make the same
// candidate twice: a pair of them asks nothing.
bool SameFeatures(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double size = std::max({1.0, a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff()});
  return (a - b).cwiseAbs().maxCoeff() <= 1e-9 * size;
}

}  // namespace

QueryGenerator::QueryGenerator(const Domain& domain, PlanningBackend& backend, Options options)
    : domain_(domain), backend_(backend), options_(std::move(options)) {
  CRED_CHECK_ARG(options_.num_diverse_weights >= 2,
                 "num_diverse_weights (M) must be >= 2, got " << options_.num_diverse_weights);
  CRED_CHECK_ARG(options_.num_candidate_weights >= options_.num_diverse_weights,
                 "num_candidate_weights (N = " << options_.num_candidate_weights
                                               << ") must be >= num_diverse_weights (M = "
                                               << options_.num_diverse_weights << ")");
  CRED_CHECK_ARG(options_.environment_evaluations >= 1,
                 "environment_evaluations must be >= 1, got " << options_.environment_evaluations);
  CRED_CHECK_ARG(options_.epsilon >= 0.0 && options_.epsilon <= 1.0,
                 "epsilon must be in [0, 1], got " << options_.epsilon);
  CRED_CHECK_ARG(std::isfinite(options_.beta) && options_.beta > 0.0,
                 "beta must be finite and > 0, got " << options_.beta);
  CRED_CHECK_ARG(std::isfinite(options_.min_info_gain) && options_.min_info_gain >= 0.0,
                 "min_info_gain must be finite and >= 0, got " << options_.min_info_gain);
  CRED_CHECK_ARG(options_.widening_steps >= 0 && options_.widening_steps <= 4,
                 "widening_steps must be in [0, 4], got " << options_.widening_steps);
  CRED_CHECK_ARG(options_.bo_batch >= 1 && options_.bo_batch <= options_.environment_evaluations,
                 "bo_batch (q) must be in [1, environment_evaluations = "
                     << options_.environment_evaluations << "], got " << options_.bo_batch);
  const long budget = static_cast<long>(options_.environment_evaluations) *
                      options_.num_diverse_weights;
  CRED_CHECK_ARG(budget <= kMaxRolloutsPerJob,
                 "environment_evaluations × M = " << budget << " exceeds " << kMaxRolloutsPerJob);
}

QueryGenerator::Scored QueryGenerator::BestPair(const std::vector<Trajectory>& candidates,
                                                const Belief& belief,
                                                bool allow_unfinished) const {
  // One representative (the first) of each set of candidates with equal features.
  std::vector<int> usable;
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    if (!allow_unfinished && !candidates[i].reached_goal) continue;
    const bool seen = std::any_of(usable.begin(), usable.end(), [&](int j) {
      return SameFeatures(candidates[i].features, candidates[j].features);
    });
    if (!seen) usable.push_back(i);
  }
  Scored best;
  best.distinct = static_cast<int>(usable.size());
  if (usable.size() < 2) return best;
  Eigen::MatrixXd features(usable.size(), domain_.feature_dim());
  for (size_t k = 0; k < usable.size(); ++k) {
    features.row(k) = candidates[usable[k]].features.transpose();
  }
  const Eigen::MatrixXd pairwise =
      PairwiseInformationGain(RewardMatrix(belief.samples, features), options_.beta);
  const auto pair = MostInformativePair(pairwise);
  best.info_gain = pair.info_gain;
  best.a = usable[pair.a];
  best.b = usable[pair.b];
  return best;
}

std::vector<std::vector<Trajectory>> QueryGenerator::Candidates(
    const std::vector<Eigen::VectorXd>& thetas, const Eigen::MatrixXd& weights,
    const Belief& belief, uint64_t seed, double* planning_ms) {
  std::vector<uint64_t> seeds;
  for (size_t i = 0; i < thetas.size(); ++i) seeds.push_back(DeriveSeed(seed, i));
  return Candidates(thetas, weights, belief, seeds, planning_ms);
}

PlanJob QueryGenerator::JobFor(const Eigen::VectorXd& theta, const Eigen::MatrixXd& weights,
                              const Belief& belief, uint64_t seed) const {
  const int m = options_.num_diverse_weights;
  PlanJob job;
  job.theta = theta;
  job.seed = seed;
  switch (TrajectoryStrategyOf(options_.method)) {
    case TrajectoryStrategy::kCounterfactual:
      job.kind = PlanJob::Kind::kOptimal;
      job.weights = weights;
      break;
    case TrajectoryStrategy::kRandomRollouts:
      job.kind = PlanJob::Kind::kRandomRollouts;
      job.count = m;
      break;
    case TrajectoryStrategy::kMeanBeliefPolicy:
      job.kind = PlanJob::Kind::kEpsilonGreedy;
      job.weights = belief.mean.transpose().replicate(m, 1);
      job.epsilon = options_.epsilon;
      break;
  }
  return job;
}

std::vector<std::vector<Trajectory>> QueryGenerator::Candidates(
    const std::vector<Eigen::VectorXd>& thetas, const Eigen::MatrixXd& weights,
    const Belief& belief, const std::vector<uint64_t>& seeds, double* planning_ms) {
  std::vector<PlanJob> jobs;
  for (size_t i = 0; i < thetas.size(); ++i) {
    jobs.push_back(JobFor(thetas[i], weights, belief, seeds[i]));
  }
  const auto start = std::chrono::steady_clock::now();
  auto out = backend_.Run(jobs);
  *planning_ms += MillisecondsSince(start);
  return out;
}

void QueryGenerator::WarmUp() const {
  if (EnvironmentStrategyOf(options_.method) != EnvironmentStrategy::kBayesianOptimization) return;
  const ParameterSpace& space = domain_.parameter_space();
  BayesianOptimizer optimizer(space.lower, space.upper, options_.bayesian_optimization);
  const Eigen::VectorXd centre = 0.5 * (space.lower + space.upper);
  const Eigen::VectorXd range = (space.upper - space.lower).cwiseMax(1e-12);
  // Any smooth objective with one interior optimum will do.
  auto objective = [&](const Eigen::VectorXd& theta) {
    return -(theta - centre).cwiseQuotient(range).squaredNorm();
  };
  const int budget = options_.environment_evaluations;
  const int init = std::min(budget, std::max(1, options_.bayesian_optimization.init_points));
  for (int i = 0; i < init; ++i) {
    const Eigen::VectorXd theta = optimizer.Suggest();
    optimizer.Register(theta, objective(theta));
  }
  for (int i = init; i < budget;) {
    const int q = std::min(std::max(1, options_.bo_batch), budget - i);
    for (const Eigen::VectorXd& theta : optimizer.SuggestBatch(q)) {
      optimizer.Register(theta, objective(theta));
    }
    i += q;
  }
}

Query QueryGenerator::Generate(const Belief& belief, int round) {
  const auto start = std::chrono::steady_clock::now();
  const int d = domain_.feature_dim();
  CRED_CHECK_ARG(round >= 1, "round must be >= 1, got " << round);
  CRED_CHECK_ARG(belief.samples.cols() == d && belief.mean.size() == d,
                 "belief has dimension " << belief.samples.cols() << ", domain '"
                                         << domain_.name() << "' has " << d << " features");
  CRED_CHECK_ARG(belief.samples.rows() >= 1, "belief has no samples");
  CRED_CHECK_ARG(belief.samples.allFinite() && belief.mean.allFinite(),
                 "belief contains NaN or Inf");

  const Method method = options_.method;
  const TrajectoryStrategy trajectories = TrajectoryStrategyOf(method);
  const ParameterSpace& space = domain_.parameter_space();
  const uint64_t round_seed = DeriveSeed(options_.seed, static_cast<uint64_t>(round));
  std::mt19937_64 rng(round_seed);
  const int m = options_.num_diverse_weights;
  const int budget = options_.environment_evaluations;

  // Counterfactual weights: N belief samples, of which the M most diverse.
  Eigen::MatrixXd weights;
  Eigen::MatrixXd drawn;
  if (trajectories == TrajectoryStrategy::kCounterfactual) {
    const int s = static_cast<int>(belief.samples.rows());
    std::vector<int> order(s);
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    order.resize(std::min(s, options_.num_candidate_weights));
    drawn.resize(order.size(), d);
    for (size_t i = 0; i < order.size(); ++i) drawn.row(i) = belief.samples.row(order[i]);
    const std::vector<int> diverse = SelectDiverseWeights(drawn, m, belief.mean);
    weights.resize(diverse.size(), d);
    for (size_t i = 0; i < diverse.size(); ++i) weights.row(i) = drawn.row(diverse[i]);
  }

  Query query;
  query.method = method;
  double best = -1.0;
  bool best_finished = false;
  const bool allow_unfinished = trajectories == TrajectoryStrategy::kRandomRollouts;
  // Scores one environment's candidates; keeps the best pair seen this round.
  // A pair that misses the goal is scored only where the environment has no
  // two candidates that reach it (e.g. ε-greedy landings that crash), and is
  // the query only when no environment of the round has such a pair.
  // Where counterfactual plans are widened if they collapse: the query's
  // environment, or the first one when no environment had a pair at all.
  Eigen::VectorXd widen_theta;
  std::vector<Trajectory> widen_pool;
  int last_distinct = 0;  // of the candidates consider() last scored
  struct Scoring {
    Scored scored;
    bool finished = true;  // the pair reaches the goal
  };
  auto score = [&](const std::vector<Trajectory>& candidates) {
    Scoring s{BestPair(candidates, belief, allow_unfinished), true};
    if (s.scored.a < 0 && !allow_unfinished) {
      s.scored = BestPair(candidates, belief, /*allow_unfinished=*/true);
      s.finished = false;
    }
    return s;
  };
  // `early`: the candidates' scoring, when done while the batch planned.
  auto consider = [&](const Eigen::VectorXd& theta, const std::vector<Trajectory>& candidates,
                      bool widened = false, const Scoring* early = nullptr) {
    const Scoring scoring = early != nullptr ? *early : score(candidates);
    const Scored& scored = scoring.scored;
    const bool finished = scoring.finished;
    last_distinct = scored.distinct;
    if (!widened) {
      ++query.environments_evaluated;
      query.trajectories_generated += static_cast<int>(candidates.size());
    }
    const bool better = finished != best_finished ? finished : scored.info_gain > best;
    if (scored.a >= 0 && (best < 0.0 || better)) {
      best = scored.info_gain;
      best_finished = finished;
      query.theta = theta;
      query.a = candidates[scored.a];
      query.b = candidates[scored.b];
      query.distinct_candidates = scored.distinct;
    }
    if (trajectories == TrajectoryStrategy::kCounterfactual &&
        (widen_theta.size() == 0 ||
         (query.theta.size() == theta.size() && query.theta == theta))) {
      widen_theta = theta;
      widen_pool = candidates;
    }
    return std::max(0.0, scored.info_gain);
  };

  switch (EnvironmentStrategyOf(method)) {
    case EnvironmentStrategy::kFixed: {
      const Eigen::VectorXd theta = domain_.default_theta();
      if (trajectories == TrajectoryStrategy::kCounterfactual) {
        consider(theta, Candidates({theta}, weights, belief, round_seed, &query.planning_ms)[0]);
        break;
      }
      // Random trajectories in the one environment get the whole budget.
      PlanJob job;
      job.theta = theta;
      if (trajectories == TrajectoryStrategy::kRandomRollouts) {
        if (!rr_pool_) {
          // Pre-generated once per session, as RR's fixed trajectory set.
          job.kind = PlanJob::Kind::kRandomRollouts;
          job.count = budget * m;
          job.seed = DeriveSeed(options_.seed, 0);
          const auto t0 = std::chrono::steady_clock::now();
          rr_pool_ = backend_.Run({job})[0];
          query.planning_ms += MillisecondsSince(t0);
        }
        consider(theta, *rr_pool_);
      } else {
        job.kind = PlanJob::Kind::kEpsilonGreedy;
        job.weights = belief.mean.transpose().replicate(budget * m, 1);
        job.epsilon = options_.epsilon;
        job.seed = round_seed;
        const auto t0 = std::chrono::steady_clock::now();
        consider(theta, backend_.Run({job})[0]);
        query.planning_ms += MillisecondsSince(t0);
      }
      break;
    }
    case EnvironmentStrategy::kRandom: {
      std::vector<Eigen::VectorXd> thetas;
      for (int i = 0; i < budget; ++i) thetas.push_back(UniformTheta(space, rng));
      const auto all = Candidates(thetas, weights, belief, round_seed, &query.planning_ms);
      for (int i = 0; i < budget; ++i) consider(thetas[i], all[i]);
      break;
    }
    case EnvironmentStrategy::kBayesianOptimization: {
      BayesianOptimizer::Options bo_options = options_.bayesian_optimization;
      bo_options.seed = DeriveSeed(round_seed, 1);
      BayesianOptimizer optimizer(space.lower, space.upper, bo_options);
      // The initial random points are independent: evaluate them as one batch.
      const int init = std::min(budget, std::max(1, bo_options.init_points));
      std::vector<Eigen::VectorXd> thetas;
      for (int i = 0; i < init; ++i) thetas.push_back(optimizer.Suggest());
      // While they are planned, the first guided suggestion's candidates
      // are drawn (the same suggestion as without, sooner).
      std::vector<std::vector<Trajectory>> first;
      ParallelFor(init < budget ? 2 : 1, ResolveThreads(bo_options.num_threads), [&](int task) {
        if (task == 0) {
          first = Candidates(thetas, weights, belief, round_seed, &query.planning_ms);
        } else {
          optimizer.PrepareNextSuggestion();
        }
      });
      for (int i = 0; i < init; ++i) optimizer.Register(thetas[i], consider(thetas[i], first[i]));
      // Then q at a time. For q > 1 a θ's plan seed depends on its index
      // alone; q = 1 goes through the one-seed overload, which derives it once
      // more (DeriveSeed(seed_of(0), 0)). Kept so that stored sessions rerun
      // to the digit, though the two differ for the same θ.
      for (int i = init; i < budget;) {
        const int q = std::min(options_.bo_batch, budget - i);
        auto seed_of = [&](int j) { return DeriveSeed(DeriveSeed(round_seed, 1000 + i + j), 0); };
        std::vector<Eigen::VectorXd> batch;
        std::vector<std::vector<Trajectory>> next;
        std::vector<std::optional<Scoring>> early(static_cast<size_t>(q));
        if (q == 1) {
          batch = optimizer.SuggestBatch(1);
          next = Candidates(batch, weights, belief, seed_of(0), &query.planning_ms);
        } else {
          // Each point goes to the planners as soon as it is chosen, so they
          // plan the first while the kriging believer chooses the next.
          const std::unique_ptr<PlanStream> stream = backend_.Stream(q);
          double sending_ms = 0.0;
          int added = 0;
          batch = optimizer.SuggestBatch(q, [&](const Eigen::VectorXd& theta) {
            const auto t0 = std::chrono::steady_clock::now();
            stream->Add(JobFor(theta, weights, belief, seed_of(added++)));
            sending_ms += MillisecondsSince(t0);
          });
          if (i + q < budget) optimizer.PrepareNextSuggestion();  // while the batch plans
          // Each environment is scored as soon as its plans are in, while
          // the batch's later ones are still planned; considered in order
          // below, as without.
          double scoring_ms = 0.0;
          const auto t0 = std::chrono::steady_clock::now();
          next = stream->Finish([&](size_t j, const std::vector<Trajectory>& candidates) {
            const auto s0 = std::chrono::steady_clock::now();
            early[j] = score(candidates);
            scoring_ms += MillisecondsSince(s0);
          });
          query.planning_ms += sending_ms + MillisecondsSince(t0) - scoring_ms;
        }
        for (int j = 0; j < q; ++j) {
          optimizer.Register(batch[j],
                             consider(batch[j], next[j], false, early[j] ? &*early[j] : nullptr));
        }
        i += q;
      }
      break;
    }
  }
  auto collapsed = [&] {
    return best < options_.min_info_gain || 2 * query.distinct_candidates < m;
  };
  if (trajectories == TrajectoryStrategy::kCounterfactual && collapsed() &&
      widen_theta.size() > 0) {
    // The M plans were too alike: plan for more weights in that environment.
    const std::vector<int> more = SelectDiverseWeights(
        drawn, std::min(static_cast<int>(drawn.rows()), 2 * m), belief.mean);
    std::normal_distribution<double> normal;
    constexpr double kSigma[] = {0.1, 0.3, 1.0};
    for (int step = 0; step < options_.widening_steps && collapsed(); ++step) {
      Eigen::MatrixXd extra;
      if (step == 0) {
        if (static_cast<int>(more.size()) <= m) continue;
        extra.resize(static_cast<Eigen::Index>(more.size()) - m, d);
        for (Eigen::Index i = 0; i < extra.rows(); ++i) extra.row(i) = drawn.row(more[m + i]);
      } else {
        extra = weights;
        for (Eigen::Index i = 0; i < extra.rows(); ++i) {
          const double norm = extra.row(i).norm();
          if (norm > 0.0) extra.row(i) /= norm;
          for (int j = 0; j < d; ++j) extra(i, j) += kSigma[step - 1] * normal(rng);
        }
      }
      std::vector<Trajectory> planned =
          Candidates({widen_theta}, extra, belief,
                     DeriveSeed(round_seed, 5000 + static_cast<uint64_t>(step)),
                     &query.planning_ms)[0];
      query.widening_weights += static_cast<int>(extra.rows());
      query.trajectories_generated += static_cast<int>(planned.size());
      widen_pool.insert(widen_pool.end(), std::make_move_iterator(planned.begin()),
                        std::make_move_iterator(planned.end()));
      consider(widen_theta, widen_pool, /*widened=*/true);
      if (query.theta.size() == widen_theta.size() && query.theta == widen_theta) {
        query.distinct_candidates = last_distinct;
      }
    }
  }
  if (best < 0.0) {
    throw std::runtime_error(MethodName(method) + " round " + std::to_string(round) +
                             ": no environment gave two candidate trajectories with "
                             "different features on domain '" +
                             domain_.name() + "'");
  }
  query.info_gain = best;
  query.generation_ms = MillisecondsSince(start);
  return query;
}

int BoBatchForWorkers(int workers, const QueryGenerator::Options& options) {
  const int m = std::max(1, options.num_diverse_weights);
  const int w = std::max(1, workers);
  const int q_max = std::max(1, std::min(kMaxDefaultBoBatch, options.environment_evaluations));
  // A step of q environments takes ceil(q·M / W) plan times (the plans are
  // shared evenly, SplitPlanJobsEvenly), with no worker idle when W divides
  // q·M. Fewer, larger steps also mean fewer message round trips, GP fits and
  // waits for a batch's last plans a round: hence the floor, and q >= W.
  for (int q = std::min(q_max, std::max(kMinDefaultBoBatch, w)); q <= q_max; ++q) {
    if (q * m % w == 0) return q;
  }
  return q_max;
}

int BoInitPointsForWorkers(int workers, const QueryGenerator::Options& options) {
  const long m = std::max(1, options.num_diverse_weights);
  const long w = std::max(1, workers);
  const long init = std::max(1, options.bayesian_optimization.init_points);
  const long steps = (init * m + w - 1) / w;
  const long fill = std::max(init, steps * w / m);
  return static_cast<int>(std::min<long>(fill, options.environment_evaluations));
}

}  // namespace cred
