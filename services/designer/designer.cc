#include "services/designer/designer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

#include "common/domain_fingerprint.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {
namespace {

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// Rounds per HISTORY message: about 24 KB each, well within a datagram.
int HistoryChunk(int feature_dim) { return std::max(1, 24000 / (16 * std::max(1, feature_dim))); }

}  // namespace

Designer::Designer(Transport& transport, const Domain& domain, PlanningBackend& backend,
                   Options options, std::function<void(const RoundReport&)> on_round)
    : transport_(transport),
      domain_(domain),
      backend_(backend),
      options_(std::move(options)),
      on_round_(std::move(on_round)),
      stamper_(options_.sender),
      generator_(domain, backend, options_.config.generator),
      subscriptions_(transport) {
  options_.config.Validate();
  CRED_CHECK_ARG(options_.retry_ms >= 10 && options_.max_retry_ms >= options_.retry_ms,
                 "retry_ms must be >= 10 and <= max_retry_ms, got " << options_.retry_ms << " and "
                                                                    << options_.max_retry_ms);
  CRED_CHECK_ARG(options_.announce_period_ms >= 10, "announce_period_ms must be >= 10");
  CRED_CHECK_ARG(options_.report_after_ms >= 10, "report_after_ms must be >= 10");
  CRED_CHECK_ARG(options_.deadline_ms >= 0 && options_.answer_timeout_ms >= 0,
                 "deadline_ms and answer_timeout_ms must be >= 0");
  CRED_CHECK_ARG(options_.max_unacknowledged_rounds >= 0, "max_unacknowledged_rounds must be >= 0");
  const Eigen::VectorXd& w = options_.config.user.w;
  if (w.size() > 0) {
    CRED_CHECK_ARG(w.size() == domain_.feature_dim(),
                   "the true w has " << w.size() << " entries, domain '" << domain_.name()
                                     << "' has " << domain_.feature_dim() << " features");
    const FeatureRanges ranges = domain_.feature_ranges();
    accuracy_.emplace(ranges.lower, ranges.upper);
    trajectory_accuracy_.emplace(domain_);
  }
  for (size_t i = 0; i < options_.resume.size(); ++i) {
    const RoundReport& r = options_.resume[i];
    CRED_CHECK_ARG(r.round == static_cast<int>(i) + 1,
                   "resumed rounds must be 1..k in order; entry " << i << " is round " << r.round);
    CRED_CHECK_ARG(r.query.a.features.size() == domain_.feature_dim() &&
                       r.query.b.features.size() == domain_.feature_dim(),
                   "resumed round " << r.round << " has features of the wrong dimension");
    CRED_CHECK_ARG(r.answer == 1 || r.answer == -1,
                   "resumed round " << r.round << " has answer " << r.answer);
  }
  CRED_CHECK_ARG(static_cast<int>(options_.resume.size()) <= options_.config.rounds,
                 "resuming " << options_.resume.size() << " rounds of a " << options_.config.rounds
                             << "-round session");
  summary_.rounds = options_.resume;
  round_ = static_cast<int>(summary_.rounds.size());
  if (options_.fingerprint.empty()) options_.fingerprint = DomainFingerprint(domain_);
  validator_.set_session_id(options_.config.session_id);
  validator_.set_feature_dim(domain_.feature_dim());
  validator_.set_theta_dim(domain_.parameter_space().dim());
  if (options_.speculate) {
    speculation_ = std::make_unique<QuerySpeculation>(domain_, backend_, options_.config);
  }
  queue_ = std::make_unique<WorkQueue>(options_.sender);
  // On the thread that builds the queries (malloc keeps an arena per
  // thread), ahead of the first one: its round then runs as fast as the others.
  queue_->Post([this] {
    try {
      generator_.WarmUp();
    } catch (const std::exception& e) {
      spdlog::warn(
          "{}: warming up Bayesian optimisation failed (the first round may be slower): {}",
          options_.sender, e.what());
    }
  });
  subscriptions_.Add<belief_t>(channels::kBelief, [this](const belief_t& m) { OnBelief(m); });
  subscriptions_.Add<preference_t>(channels::kPreference,
                                   [this](const preference_t& m) { OnPreference(m); });
  subscriptions_.Add<ack_t>(channels::kAck, [this](const ack_t& m) { OnAck(m); });
  subscriptions_.Add<heartbeat_t>(channels::kHeartbeat,
                                  [this](const heartbeat_t& m) { OnHeartbeat(m); });
}

Designer::~Designer() {
  subscriptions_.Clear();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    phase_ = Phase::kDone;
  }
  cv_.notify_all();
  if (watchdog_.joinable()) watchdog_.join();
  queue_.reset();
  speculation_.reset();
}

std::vector<Designer::RoundReport> Designer::ReportsFromStore(
    const std::vector<RoundRecord>& rounds) {
  std::vector<RoundReport> out;
  for (const RoundRecord& r : rounds) {
    RoundReport report;
    report.round = r.round;
    report.query.method = ParseMethod(r.method);
    report.query.theta = r.theta;
    report.query.a = r.a;
    report.query.b = r.b;
    report.query.info_gain = r.info_gain;
    report.query.environments_evaluated = r.environments_evaluated;
    report.query.generation_ms = r.generation_ms;
    report.answer = r.answer;
    report.belief_mean = r.belief_mean;
    report.accuracy = r.accuracy;
    report.trajectory_accuracy = r.trajectory_accuracy;
    report.query.distinct_candidates = r.distinct_candidates.value_or(0);
    report.wall_ms = r.wall_ms;
    report.response_ms = r.response_ms.value_or(0.0);
    report.answer_source = r.answer_source;
    out.push_back(std::move(report));
  }
  return out;
}

int64_t Designer::rejected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rejected_;
}

void Designer::Reject(const char* channel, const header_t& header, const std::string& reason) {
  ++rejected_;
  spdlog::warn("{}: rejected {} from '{}' (session '{}', round {}): {}", options_.sender, channel,
               header.sender, header.session_id, header.round, reason);
}

int Designer::RetryInterval(int retries) const {
  int64_t ms = options_.retry_ms;
  for (int i = 0; i < retries && ms < options_.max_retry_ms; ++i) ms *= 2;
  return static_cast<int>(std::min<int64_t>(ms, options_.max_retry_ms));
}

void Designer::SetPhase(Phase phase) {
  phase_ = phase;
  const auto now = Clock::now();
  phase_since_ = now;
  last_resend_ = now;
  last_report_ = now;
  resends_ = 0;
  announcements_ = 0;
  cv_.notify_all();
}

session_start_t Designer::AnnouncementLocked() {
  const SessionConfig& c = options_.config;
  session_start_t m{};
  m.header = stamper_.Make(c.session_id, 0);
  m.domain = domain_.name();
  m.method = MethodName(c.generator.method);
  m.seed = static_cast<int64_t>(c.seed);
  m.config_json = c.ToJson().dump();
  m.num_rounds = c.rounds;
  m.num_features = MessageCount(domain_.feature_dim(), "features");
  m.feature_names = domain_.feature_names();
  m.feature_units = domain_.feature_units();
  m.feature_units.resize(m.feature_names.size());  // "" where the domain gives none
  m.theta_dim = MessageCount(domain_.parameter_space().dim(), "theta");
  m.has_true_w = c.user.w.size() > 0;
  m.true_w = m.has_true_w ? ToStdVector(c.user.w) : std::vector<double>(m.num_features, 0.0);
  m.fingerprint = options_.fingerprint;
  // While the answer of the open round is in, the belief wanted is the one
  // after it (the re-sent QUERY and the collector's repeated answer bring a
  // sampler that lost them up to date).
  const bool answered = phase_ == Phase::kAnswer && answer_.has_value();
  m.num_answers = static_cast<int32_t>(summary_.rounds.size()) + (answered ? 1 : 0);
  m.want_belief = phase_ == Phase::kStarting || phase_ == Phase::kBelief || answered;
  return m;
}

void Designer::Start() {
  session_start_t announcement;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    CRED_CHECK_ARG(!started_, "the designer was already started");
    started_ = true;
    SetPhase(options_.require_recorder ? Phase::kStarting : Phase::kBelief);
    announcement = AnnouncementLocked();
    last_announce_ = Clock::now();
  }
  spdlog::info("{}: session '{}': {} on {}, {} rounds{} (domain fingerprint {})", options_.sender,
               options_.config.session_id, MethodName(options_.config.generator.method),
               domain_.name(), options_.config.rounds,
               options_.resume.empty()
                   ? ""
                   : ", resumed after round " + std::to_string(options_.resume.size()),
               options_.fingerprint);
  transport_.Publish(channels::kSessionStart, announcement);
  if (!options_.require_recorder) {
    std::lock_guard<std::mutex> lock(mutex_);
    AllRoundsHeldLocked();
  }
  watchdog_ = std::thread([this] { Watchdog(); });
}

bool Designer::AllRoundsHeldLocked() {
  if (static_cast<int>(summary_.rounds.size()) < options_.config.rounds) return false;
  // Resumed with every round stored (a designer killed between the last
  // round's acknowledgement and the session end): only the end is left.
  EndLocked(session_end_t::WHY_COMPLETED, "");
  return true;
}

void Designer::OnHeartbeat(const heartbeat_t& beat) {
  if (!validator_.Check(beat).empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (beat.state == heartbeat_t::STATE_STOPPING) return;
  heard_role_[beat.role] = Clock::now();
}

void Designer::OnAck(const ack_t& ack) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!started_ || phase_ == Phase::kDone || ack.header.session_id != options_.config.session_id) {
    return;
  }
  if (std::string bad = CheckSender(ack.header, channels::kAck);
      !bad.empty() || !(bad = validator_.Check(ack)).empty()) {
    return Reject(channels::kAck, ack.header, bad);
  }
  const std::string& id = options_.config.session_id;
  if (ack.channel == channels::kSessionStart) {
    if (phase_ != Phase::kStarting) return;
    std::string refusal;
    if (ack.status != ack_t::STORED) {
      refusal = "the recorder refused session '" + id + "': " + ack.detail;
    } else if (ack.session_status == "completed" || ack.session_status == "incomplete") {
      refusal = "session '" + id + "' is already " + ack.session_status +
                " in the recorder's database (" + std::to_string(ack.rounds_stored) +
                " rounds); give another --session-id";
    } else if (ack.rounds_stored > static_cast<int>(summary_.rounds.size())) {
      refusal = "the recorder already holds " + std::to_string(ack.rounds_stored) +
                " rounds of session '" + id +
                "'; continue it with `cred run --resume <db> "
                "--session " +
                id + "`";
    }
    if (!refusal.empty()) {
      // Nothing of ours is stored: end without a SESSION_END, which would
      // relabel the session the database holds.
      spdlog::error("{}: {}", options_.sender, refusal);
      summary_.completed = false;
      summary_.error = refusal;
      SetPhase(Phase::kDone);
      return;
    }
    SetPhase(Phase::kBelief);
    if (AllRoundsHeldLocked()) return;
    if (pending_belief_) {
      const belief_t belief = std::move(*pending_belief_);
      pending_belief_.reset();
      HandleBelief(belief);
    }
    return;
  }
  if (ack.channel == channels::kRound) {
    const int round = ack.header.round;
    if (!unacknowledged_.count(round)) return;  // a repeated acknowledgement
    if (ack.status != ack_t::STORED) {
      unacknowledged_.erase(round);
      return EndLocked(session_end_t::WHY_ABORTED,
                       "the recorder refused round " + std::to_string(round) + ": " + ack.detail);
    }
    unacknowledged_.erase(round);
    if (phase_ == Phase::kRecorder) {
      if (round_ >= options_.config.rounds) {
        if (unacknowledged_.empty()) EndLocked(session_end_t::WHY_COMPLETED, "");
      } else if (static_cast<int>(unacknowledged_.size()) <= options_.max_unacknowledged_rounds &&
                 next_belief_) {
        const Belief belief = std::move(*next_belief_);
        next_belief_.reset();
        StartRound(belief);
      }
    } else if (phase_ == Phase::kEnding && end_acknowledged_ && unacknowledged_.empty()) {
      SetPhase(Phase::kDone);
    }
    cv_.notify_all();
    return;
  }
  if (ack.channel == channels::kSessionEnd && phase_ == Phase::kEnding) {
    if (ack.status != ack_t::STORED) {
      spdlog::error("{}: the recorder refused the session end: {}", options_.sender, ack.detail);
      if (summary_.error.empty())
        summary_.error = "the recorder refused the session end: " + ack.detail;
      summary_.completed = false;
    }
    end_acknowledged_ = true;
    // Rounds still unacknowledged (an interrupted session) are waited for too.
    if (unacknowledged_.empty()) {
      SetPhase(Phase::kDone);
    }
  }
}

void Designer::OnPreference(const preference_t& preference) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (phase_ == Phase::kDone) return;
  if (preference.header.session_id == options_.config.session_id &&
      (preference.header.round < round_ || (answer_ && preference.header.round == round_))) {
    return;  // a duplicate, or a repeat of an answer we hold
  }
  std::string bad = CheckHeader(preference.header, options_.config.session_id, round_, round_);
  if (bad.empty()) bad = CheckSender(preference.header, channels::kPreference);
  if (bad.empty()) bad = validator_.Check(preference);
  if (bad.empty() && phase_ != Phase::kAnswer)
    bad = "the query of this round has not been published";
  if (bad.empty() && preference.answer != preference_t::PREFER_A &&
      preference.answer != preference_t::PREFER_B && preference.answer != preference_t::WITHDRAWN) {
    bad = "answer must be +1 (A) or -1 (B), got " + std::to_string(preference.answer);
  }
  if (!bad.empty()) return Reject(channels::kPreference, preference.header, bad);
  if (preference.answer == preference_t::WITHDRAWN) {
    // A person left: no answer will come, and waiting for the deadline helps no one.
    return EndLocked(session_end_t::WHY_ABORTED,
                     "the participant left at round " + std::to_string(round_) + " (" +
                         preference.source + " collector: " +
                         (preference.reason.empty() ? "no reason given" : preference.reason) + ")");
  }
  answer_ = preference.answer;
  answer_message_ = preference;
  answered_at_ = Clock::now();
  // Progress: the wait is now for the belief after this answer.
  phase_since_ = Clock::now();
  resends_ = 0;
  announcements_ = 0;
  if (pending_belief_) {
    const belief_t belief = std::move(*pending_belief_);
    pending_belief_.reset();
    HandleBelief(belief);
  }
}

void Designer::OnBelief(const belief_t& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  HandleBelief(message);
}

void Designer::SendHistory(int from_answer) {
  const auto now = Clock::now();
  if (now - last_history_ < std::chrono::milliseconds(options_.retry_ms)) return;
  last_history_ = now;
  const int held = static_cast<int>(summary_.rounds.size());
  const int d = domain_.feature_dim();
  const int chunk = HistoryChunk(d);
  spdlog::info("{}: the belief sampler holds {} answers, the session {}: sending it rounds {}..{}",
               options_.sender, from_answer, held, from_answer + 1, held);
  for (int first = from_answer; first < held; first += chunk) {
    history_t h{};
    h.header = stamper_.Make(options_.config.session_id, 0);
    h.first_round = first + 1;
    const int n = std::min(chunk, held - first);
    h.num_rounds = MessageCount(static_cast<size_t>(n), "history rounds");
    h.num_features = MessageCount(static_cast<size_t>(d), "features");
    for (int k = first; k < first + n; ++k) {
      const RoundReport& r = summary_.rounds[static_cast<size_t>(k)];
      h.answers.push_back(static_cast<int8_t>(r.answer));
      h.features_a.push_back(ToStdVector(r.query.a.features));
      h.features_b.push_back(ToStdVector(r.query.b.features));
    }
    transport_.Publish(channels::kHistory, h);
  }
}

void Designer::HandleBelief(const belief_t& message) {
  if (!started_ || phase_ == Phase::kDone || phase_ == Phase::kEnding) return;
  const std::string& session = options_.config.session_id;
  const int held = static_cast<int>(summary_.rounds.size());
  if (const std::string bad = CheckSender(message.header, channels::kBelief); !bad.empty()) {
    return Reject(channels::kBelief, message.header, bad);
  }
  if (message.header.session_id == session && message.num_answers >= 0) {
    if (message.num_answers < held) {
      // A sampler that lags (restarted, resumed, or lost an answer).
      if (validator_.Check(message).empty()) SendHistory(message.num_answers);
      return;
    }
    if (message.num_answers == held && phase_ != Phase::kBelief && phase_ != Phase::kStarting) {
      return;  // the belief this round was built on, again
    }
  }
  const bool closes_round = phase_ == Phase::kAnswer || phase_ == Phase::kBuilding;
  const int expected = closes_round ? round_ : held;
  std::string bad = CheckHeader(message.header, session, expected + 1, expected + 1);
  if (bad.empty()) bad = validator_.Check(message);
  if (bad.empty() && message.num_answers != expected) {
    bad = "belief conditions on " + std::to_string(message.num_answers) +
          " answers, the designer holds " + std::to_string(expected);
  }
  if (bad.empty() && (phase_ == Phase::kStarting || (closes_round && !answer_))) {
    // Before the recorder acknowledged the session, or before the answer it
    // follows arrived (messages of different senders may cross on udpm).
    pending_belief_ = message;
    return;
  }
  if (bad.empty() && phase_ == Phase::kRecorder) return;  // the next round waits for the recorder
  Belief belief;
  if (bad.empty()) {
    try {
      belief = FromMessage(message, domain_.feature_dim());
    } catch (const std::exception& e) {
      bad = e.what();
    }
  }
  if (!bad.empty()) return Reject(channels::kBelief, message.header, bad);

  if (!closes_round) {
    StartRound(belief);
    return;
  }
  // Round round_ is complete: its answer is in and the belief updated.
  RoundReport report;
  report.round = round_;
  report.query = query_;
  report.answer = *answer_;
  report.belief_mean = belief.mean;
  if (accuracy_) {
    report.accuracy = accuracy_->Evaluate(options_.config.user.w, belief.mean);
    report.trajectory_accuracy =
        trajectory_accuracy_->Evaluate(options_.config.user.w, belief.mean);
  }
  report.wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - round_start_).count();
  report.response_ms = answer_message_.response_ms;
  report.answer_source = answer_message_.source;
  round_t r{};
  r.header = stamper_.Make(session, round_);
  r.method = MethodName(query_.method);
  r.theta_dim = MessageCount(query_.theta.size(), "theta");
  r.theta = ToStdVector(query_.theta);
  r.num_features = MessageCount(domain_.feature_dim(), "features");
  r.features_a = ToStdVector(query_.a.features);
  r.features_b = ToStdVector(query_.b.features);
  r.info_gain = query_.info_gain;
  r.answer = static_cast<int8_t>(*answer_);
  r.belief_mean = ToStdVector(belief.mean);
  r.has_accuracy = report.accuracy.has_value();
  r.accuracy = report.accuracy.value_or(0.0);
  r.trajectory_accuracy = report.trajectory_accuracy.value_or(0.0);
  r.wall_ms = report.wall_ms;
  r.generation_ms = query_.generation_ms;
  r.environments_evaluated = query_.environments_evaluated;
  r.distinct_candidates = query_.distinct_candidates;
  r.response_ms = report.response_ms;
  r.answer_source = report.answer_source;
  transport_.Publish(channels::kRound, r);
  if (options_.require_recorder) {
    const auto now = Clock::now();
    unacknowledged_[round_] = {r, query_message_, now, 0};
  }
  if (on_round_) queue_->Post([this, report] { on_round_(report); });
  summary_.rounds.push_back(std::move(report));
  if (!options_.summary_keeps_paths) {
    for (Trajectory* t : {&summary_.rounds.back().query.a, &summary_.rounds.back().query.b}) {
      t->path = {};
      t->states = {};
    }
  }
  answer_.reset();
  if (round_ >= options_.config.rounds) {
    if (unacknowledged_.empty()) {
      EndLocked(session_end_t::WHY_COMPLETED, "");
    } else {
      SetPhase(Phase::kRecorder);
    }
    return;
  }
  if (static_cast<int>(unacknowledged_.size()) > options_.max_unacknowledged_rounds) {
    next_belief_ = belief;
    SetPhase(Phase::kRecorder);
    return;
  }
  StartRound(belief);
}

void Designer::StartRound(const Belief& belief) {
  ++round_;
  pending_belief_.reset();
  next_belief_.reset();
  answer_.reset();
  round_start_ = Clock::now();
  SetPhase(Phase::kBuilding);
  const int round = round_;
  queue_->Post([this, round, belief] { BuildQuery(round, belief); });
}

void Designer::BuildQuery(int round, const Belief& belief) {
  try {
    // A query prepared while the answer was awaited is the one this belief
    // gets (the generator is deterministic); else build it now.
    std::optional<Query> prepared;
    if (speculation_) prepared = speculation_->Take(round, belief);
    backend_.BeginRound(options_.config.session_id, round);
    Query query = prepared ? std::move(*prepared) : generator_.Generate(belief, round);
    const query_t message = ToMessage(query, stamper_.Make(options_.config.session_id, round));
    // The collector refuses a malformed query, and an answer is awaited with
    // no limit by default (a person may take their time): a query this
    // designer would refuse itself (a domain's bug, a NaN in a path) ends the
    // session with the reason instead of leaving it waiting.
    if (const std::string bad = validator_.Check(message); !bad.empty())
      throw std::runtime_error("the query built is malformed (" + bad + "); not published");
    std::vector<Preference> answers;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (phase_ != Phase::kBuilding || round != round_) return;
      query_ = query;
      query_message_ = message;
      SetPhase(Phase::kAnswer);
      if (round > 1 && answered_at_ != Clock::time_point()) {
        summary_.next_query_ms.push_back(
            std::chrono::duration<double, std::milli>(Clock::now() - answered_at_).count());
      }
      for (const RoundReport& r : summary_.rounds) {
        answers.push_back({r.query.a.features, r.query.b.features, r.answer > 0 ? Answer::kA : Answer::kB});
      }
    }
    transport_.Publish(channels::kQuery, message);
    if (speculation_ && static_cast<int>(answers.size()) == round - 1) {
      speculation_->Begin(round, std::move(answers), query, belief);
    }
  } catch (const std::exception& e) {
    spdlog::error("{}: round {} failed: {}", options_.sender, round, e.what());
    std::lock_guard<std::mutex> lock(mutex_);
    EndLocked(session_end_t::WHY_ABORTED, "round " + std::to_string(round) + ": " + e.what());
  }
}

void Designer::EndLocked(int8_t why, const std::string& detail) {
  if (phase_ == Phase::kEnding || phase_ == Phase::kDone) return;
  summary_.completed = why == session_end_t::WHY_COMPLETED;
  summary_.interrupted = why == session_end_t::WHY_INTERRUPTED;
  summary_.error = detail;
  if (!detail.empty()) spdlog::warn("{}: session ends: {}", options_.sender, detail);
  end_message_ = session_end_t{};
  end_message_.header =
      stamper_.Make(options_.config.session_id, static_cast<int32_t>(summary_.rounds.size()));
  end_message_.why = why;
  end_message_.detail = detail;
  end_message_.rounds_completed = static_cast<int32_t>(summary_.rounds.size());
  try {
    transport_.Publish(channels::kSessionEnd, end_message_);
  } catch (const std::exception& e) {
    spdlog::error("{}: cannot publish the session end: {}", options_.sender, e.what());
  }
  if (options_.require_recorder) {
    SetPhase(Phase::kEnding);
  } else {
    SetPhase(Phase::kDone);
  }
}

void Designer::Interrupt(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!started_) {
    summary_.interrupted = true;
    summary_.error = why;
    SetPhase(Phase::kDone);
    return;
  }
  EndLocked(session_end_t::WHY_INTERRUPTED, why);
}

std::string Designer::WaitingForLocked(Clock::time_point now, bool* alive) const {
  const auto heard = [&](const char* role) {
    const auto it = heard_role_.find(role);
    const bool recent =
        it != heard_role_.end() &&
        now - it->second < std::chrono::milliseconds(std::max(1000, options_.report_after_ms));
    return std::make_pair(
        recent,
        it == heard_role_.end() ? std::string(" (never heard from a ") + role + ")"
        : recent                ? std::string(" (a ") + role + " is alive)"
                 : fmt::format(" (no {} heartbeat for {:.1f} s)", role, Seconds(now - it->second)));
  };
  std::pair<bool, std::string> who;
  std::string what;
  switch (phase_) {
    case Phase::kStarting:
      who = heard(kRecorderRole);
      what = "the recorder's acknowledgement of the session";
      break;
    case Phase::kBelief:
      who = heard(kBeliefSamplerRole);
      what = "a BELIEF after " + std::to_string(summary_.rounds.size()) +
             " answers from the belief sampler";
      break;
    case Phase::kAnswer:
      if (answer_) {
        who = heard(kBeliefSamplerRole);
        what = "the BELIEF after round " + std::to_string(round_) +
               "'s answer from the belief sampler";
      } else {
        who = heard(kPreferenceCollectorRole);
        what = "the answer to round " + std::to_string(round_) + " from the preference collector";
      }
      break;
    case Phase::kRecorder:
    case Phase::kEnding: {
      who = heard(kRecorderRole);
      std::string rounds;
      for (const auto& [k, u] : unacknowledged_)
        rounds += (rounds.empty() ? "" : ", ") + std::to_string(k);
      what = phase_ == Phase::kEnding && unacknowledged_.empty()
                 ? "the recorder's acknowledgement of the session end"
                 : "the recorder's acknowledgement of rounds " + rounds;
      break;
    }
    default:
      return "";
  }
  *alive = who.first;
  return what + who.second;
}

void Designer::Watchdog() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (phase_ != Phase::kDone) {
    cv_.wait_for(lock, std::chrono::milliseconds(20));
    if (phase_ == Phase::kDone) break;
    const auto now = Clock::now();
    const auto since = [&](Clock::time_point t) { return now - t; };
    const auto ms = [](int v) { return std::chrono::milliseconds(v); };
    std::vector<std::pair<const char*, std::function<void()>>> sends;

    // SESSION_START all session long; faster while a belief or the recorder is awaited.
    const bool eager = phase_ == Phase::kStarting || phase_ == Phase::kBelief ||
                       (phase_ == Phase::kAnswer && answer_.has_value());
    if (since(last_announce_) >=
        ms(eager ? RetryInterval(announcements_) : options_.announce_period_ms)) {
      last_announce_ = now;
      if (eager) ++announcements_;
      const session_start_t m = AnnouncementLocked();
      sends.emplace_back("announce", [this, m] { transport_.Publish(channels::kSessionStart, m); });
    }
    // The open query, until its answer comes (the collector repeats a lost answer).
    if (phase_ == Phase::kAnswer && since(last_resend_) >= ms(RetryInterval(resends_))) {
      last_resend_ = now;
      ++resends_;
      query_t m = query_message_;
      m.header = stamper_.Make(options_.config.session_id, round_);
      sends.emplace_back("query", [this, m] { transport_.Publish(channels::kQuery, m); });
    }
    // Rounds the recorder has not acknowledged, each with its QUERY (paths).
    int budget = 8;
    for (auto& [k, u] : unacknowledged_) {
      if (budget-- == 0) break;
      if (since(u.sent) < ms(RetryInterval(u.retries))) continue;
      u.sent = now;
      ++u.retries;
      query_t q = u.query;
      round_t r = u.round;
      q.header = stamper_.Make(options_.config.session_id, k);
      r.header = stamper_.Make(options_.config.session_id, k);
      sends.emplace_back("round", [this, q, r] {
        transport_.Publish(channels::kQuery, q);
        transport_.Publish(channels::kRound, r);
      });
    }
    if (phase_ == Phase::kEnding && since(last_resend_) >= ms(RetryInterval(resends_))) {
      last_resend_ = now;
      ++resends_;
      session_end_t m = end_message_;
      m.header = stamper_.Make(options_.config.session_id, end_message_.header.round);
      sends.emplace_back("end", [this, m] { transport_.Publish(channels::kSessionEnd, m); });
    }

    // How long the current wait has gone without progress.
    const auto waited = since(phase_since_);
    bool alive = false;
    const std::string waiting = phase_ == Phase::kBuilding ? "" : WaitingForLocked(now, &alive);
    if (!waiting.empty() && waited >= ms(options_.report_after_ms) &&
        since(last_report_) >= ms(options_.report_after_ms)) {
      last_report_ = now;
      const bool thinking = phase_ == Phase::kAnswer && !answer_ && alive;
      if (thinking) {
        spdlog::info("{}: round {}: waiting {:.0f} s for {}", options_.sender, round_,
                     Seconds(waited), waiting);
      } else {
        spdlog::warn("{}: round {}: no progress for {:.1f} s: waiting for {}; re-sending",
                     options_.sender, round_, Seconds(waited), waiting);
      }
    }
    // The deadline: end the session with the reason.
    const bool person_thinking = phase_ == Phase::kAnswer && !answer_ && alive;
    const bool over_deadline = options_.deadline_ms > 0 && waited >= ms(options_.deadline_ms);
    const bool over_answer_timeout = phase_ == Phase::kAnswer && !answer_ &&
                                     options_.answer_timeout_ms > 0 &&
                                     waited >= ms(options_.answer_timeout_ms);
    if (!waiting.empty() && ((over_deadline && !person_thinking) || over_answer_timeout)) {
      const std::string reason =
          fmt::format("no progress for {:.0f} s: waited for {}", Seconds(waited), waiting);
      if (phase_ == Phase::kStarting) {
        // No recorder acknowledged the session: nothing is stored to end.
        spdlog::error("{}: {}", options_.sender, reason);
        summary_.completed = false;
        summary_.error = reason + "; is cred-recorder running on this LCM URL?";
        SetPhase(Phase::kDone);
      } else if (phase_ == Phase::kEnding) {
        spdlog::error("{}: {}", options_.sender, reason);
        summary_.completed = false;
        if (summary_.error.empty()) summary_.error = reason;
        SetPhase(Phase::kDone);
      } else if (phase_ == Phase::kRecorder) {
        // The recorder is what is silent: no one is left to acknowledge the end.
        EndLocked(session_end_t::WHY_ABORTED, reason);
        SetPhase(Phase::kDone);
      } else {
        EndLocked(session_end_t::WHY_ABORTED, reason);
      }
    }
    if (sends.empty()) continue;
    lock.unlock();
    for (auto& [what, send] : sends) {
      try {
        send();
      } catch (const std::exception& e) {
        spdlog::error("{}: cannot re-send ({}): {}", options_.sender, what, e.what());
      }
    }
    lock.lock();
  }
}

Designer::Summary Designer::Wait(int timeout_ms) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                    [this] { return phase_ == Phase::kDone; })) {
    Summary s = summary_;
    s.completed = false;
    s.error = "timed out after " + std::to_string(timeout_ms) + " ms";
    return s;
  }
  // Let the last progress callbacks run before the caller reads the summary.
  lock.unlock();
  while (queue_->pending() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (speculation_) speculation_->Cancel();
  lock.lock();
  Summary s = summary_;
  if (speculation_) s.speculation = speculation_->stats();
  return s;
}

}  // namespace cred
