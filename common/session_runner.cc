#include "common/session_runner.h"

#include <chrono>

#include "common/check.h"

namespace cred {
namespace {

RewardAccuracy MakeAccuracy(const Domain& domain) {
  const FeatureRanges ranges = domain.feature_ranges();
  return RewardAccuracy(ranges.lower, ranges.upper);
}

// The QUERY message carries drawing paths in float32; the recorder stores them so.
Trajectory AsRecorded(const Trajectory& t) {
  Trajectory r = t;
  for (Eigen::Vector2d& p : r.path) {
    p = Eigen::Vector2d(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  return r;
}

int64_t NowUtime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

Belief AsTransmitted(const Belief& belief) {
  Belief b = belief;
  b.samples = belief.samples.cast<float>().cast<double>();
  return b;
}

SessionRunner::SessionRunner(const Domain& domain, PlanningBackend& backend, SessionConfig config)
    : domain_(domain),
      backend_(backend),
      config_(std::move(config)),
      accuracy_(MakeAccuracy(domain)),
      trajectory_accuracy_(domain) {
  config_.Validate();
  CRED_CHECK_ARG(config_.user.kind == UserConfig::Kind::kSimulated,
                 "session '" << config_.session_id << "': a session runner needs a simulated user");
  CRED_CHECK_ARG(config_.user.w.size() == domain_.feature_dim(),
                 "session '" << config_.session_id << "': the user's w has "
                             << config_.user.w.size() << " entries, domain '" << domain_.name()
                             << "' has " << domain_.feature_dim() << " features");
}

SessionRecord SessionRunner::Record(int64_t started_utime) const {
  SessionRecord s;
  s.id = config_.session_id;
  s.domain = domain_.name();
  s.method = MethodName(config_.generator.method);
  s.seed = config_.seed;
  s.config_json = config_.ToJson().dump();
  s.feature_names = domain_.feature_names();
  s.theta_dim = domain_.parameter_space().dim();
  s.num_rounds = config_.rounds;
  s.true_w = config_.user.w;
  s.started_utime = started_utime;
  return s;
}

Belief SessionRunner::SampleBelief(const std::vector<Preference>& answers) const {
  BeliefSampler::Options options = config_.belief;
  options.seed = BeliefSeed(config_.seed, static_cast<int>(answers.size()));
  return BeliefSampler(options).Sample(domain_.feature_dim(), answers);
}

std::vector<RoundRecord> SessionRunner::Run(
    const std::function<void(const RoundRecord&)>& on_round) {
  // Like the preference collector: answers depend on (user seed, round) only.
  SimulatedUser::Options user_options;
  user_options.w = config_.user.w;
  if (config_.user.beta > 0) {
    user_options.rationality = SimulatedUser::Rationality::kBoltzmann;
    user_options.beta = config_.user.beta;
  }
  user_options.seed = config_.user.seed;
  SimulatedUser user(user_options);
  QueryGenerator generator(domain_, backend_, config_.generator);

  std::vector<Preference> answers;
  std::vector<RoundRecord> records;
  Belief belief = SampleBelief(answers);
  for (int round = 1; round <= config_.rounds; ++round) {
    const auto start = std::chrono::steady_clock::now();
    backend_.BeginRound(config_.session_id, round);
    const Query query = generator.Generate(AsTransmitted(belief), round);
    const Answer answer = user.Choose(round, query.a.features, query.b.features);
    answers.push_back({query.a.features, query.b.features, answer});
    belief = SampleBelief(answers);

    RoundRecord r;
    r.session_id = config_.session_id;
    r.round = round;
    r.method = MethodName(query.method);
    r.theta = query.theta;
    r.a = AsRecorded(query.a);
    r.b = AsRecorded(query.b);
    r.info_gain = query.info_gain;
    r.answer = AnswerSign(answer);
    r.belief_mean = belief.mean;
    r.accuracy = accuracy_.Evaluate(config_.user.w, belief.mean);
    r.trajectory_accuracy = trajectory_accuracy_.Evaluate(config_.user.w, belief.mean);
    r.distinct_candidates = query.distinct_candidates;
    r.wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    r.generation_ms = query.generation_ms;
    r.environments_evaluated = query.environments_evaluated;
    r.utime = NowUtime();
    if (on_round) on_round(r);
    records.push_back(std::move(r));
  }
  return records;
}

}  // namespace cred
