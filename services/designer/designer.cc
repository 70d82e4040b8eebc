#include "services/designer/designer.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {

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
  const Eigen::VectorXd& w = options_.config.user.w;
  if (w.size() > 0) {
    CRED_CHECK_ARG(w.size() == domain_.feature_dim(),
                   "the true w has " << w.size() << " entries, domain '" << domain_.name()
                                     << "' has " << domain_.feature_dim() << " features");
    const FeatureRanges ranges = domain_.feature_ranges();
    accuracy_.emplace(ranges.lower, ranges.upper);
  }
  validator_.set_session_id(options_.config.session_id);
  validator_.set_feature_dim(domain_.feature_dim());
  validator_.set_theta_dim(domain_.parameter_space().dim());
  queue_ = std::make_unique<WorkQueue>(options_.sender);
  subscriptions_.Add<belief_t>(channels::kBelief, [this](const belief_t& m) { OnBelief(m); });
  subscriptions_.Add<preference_t>(channels::kPreference,
                                   [this](const preference_t& m) { OnPreference(m); });
}

Designer::~Designer() {
  subscriptions_.Clear();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
  }
  cv_.notify_all();
  if (announce_thread_.joinable()) announce_thread_.join();
  queue_.reset();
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

void Designer::Announce() {
  const SessionConfig& c = options_.config;
  session_start_t m;
  m.header = stamper_.Make(c.session_id, 0);
  m.domain = domain_.name();
  m.method = MethodName(c.generator.method);
  m.seed = static_cast<int64_t>(c.seed);
  m.config_json = c.ToJson().dump();
  m.num_rounds = c.rounds;
  m.num_features = MessageCount(domain_.feature_dim(), "features");
  m.feature_names = domain_.feature_names();
  m.theta_dim = MessageCount(domain_.parameter_space().dim(), "theta");
  m.has_true_w = c.user.w.size() > 0;
  m.true_w = m.has_true_w ? ToStdVector(c.user.w) : std::vector<double>(m.num_features, 0.0);
  transport_.Publish(channels::kSessionStart, m);
}

void Designer::Start() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    CRED_CHECK_ARG(!started_, "the designer was already started");
    started_ = true;
  }
  spdlog::info("{}: session '{}': {} on {}, {} rounds", options_.sender,
               options_.config.session_id, MethodName(options_.config.generator.method),
               domain_.name(), options_.config.rounds);
  announce_thread_ = std::thread([this] { AnnounceLoop(); });
}

void Designer::AnnounceLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!heard_belief_ && !finished_) {
    lock.unlock();
    try {
      Announce();
    } catch (const std::exception& e) {
      spdlog::error("{}: cannot announce the session: {}", options_.sender, e.what());
    }
    lock.lock();
    cv_.wait_for(lock, std::chrono::milliseconds(options_.announce_period_ms),
                 [this] { return heard_belief_ || finished_; });
  }
}

void Designer::OnPreference(const preference_t& preference) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (finished_) return;
  if (preference.header.session_id == options_.config.session_id && answer_ &&
      preference.header.round == round_) {
    return;  // duplicate delivery of the answer we hold
  }
  std::string bad = CheckHeader(preference.header, options_.config.session_id, round_, round_);
  if (bad.empty()) bad = validator_.Check(preference);
  if (bad.empty() && !query_ready_) bad = "the query of this round has not been published";
  if (bad.empty() && preference.answer != preference_t::PREFER_A &&
      preference.answer != preference_t::PREFER_B) {
    bad = "answer must be +1 (A) or -1 (B), got " + std::to_string(preference.answer);
  }
  if (!bad.empty()) return Reject(channels::kPreference, preference.header, bad);
  answer_ = preference.answer;
  if (pending_belief_) {
    const belief_t belief = std::move(*pending_belief_);
    pending_belief_.reset();
    HandleBelief(belief, lock);
  }
}

void Designer::OnBelief(const belief_t& message) {
  std::unique_lock<std::mutex> lock(mutex_);
  HandleBelief(message, lock);
}

void Designer::HandleBelief(const belief_t& message, std::unique_lock<std::mutex>& lock) {
  if (finished_ || !started_) return;
  const std::string& session = options_.config.session_id;
  if (message.header.session_id == session && message.num_answers < round_) return;  // stale
  std::string bad = CheckHeader(message.header, session, round_ + 1, round_ + 1);
  if (bad.empty()) bad = validator_.Check(message);
  if (bad.empty() && message.num_answers != round_) {
    bad = "belief conditions on " + std::to_string(message.num_answers) + " answers, expected " +
          std::to_string(round_);
  }
  if (bad.empty() && round_ >= 1 && (!query_ready_ || !answer_)) {
    // Messages of different senders may arrive out of order on udpm: keep
    // the belief until the answer it follows arrives.
    pending_belief_ = message;
    return;
  }
  Belief belief;
  if (bad.empty()) {
    try {
      belief = FromMessage(message, domain_.feature_dim());
    } catch (const std::exception& e) {
      bad = e.what();
    }
  }
  if (!bad.empty()) return Reject(channels::kBelief, message.header, bad);
  heard_belief_ = true;
  cv_.notify_all();

  if (round_ >= 1) {
    // Round round_ is complete: its answer is in and the belief updated.
    RoundReport report;
    report.round = round_;
    report.query = query_;
    report.answer = *answer_;
    report.belief_mean = belief.mean;
    if (accuracy_) report.accuracy = accuracy_->Evaluate(options_.config.user.w, belief.mean);
    report.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                               round_start_)
                         .count();
    round_t r;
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
    r.wall_ms = report.wall_ms;
    r.generation_ms = query_.generation_ms;
    r.environments_evaluated = query_.environments_evaluated;
    transport_.Publish(channels::kRound, r);
    summary_.rounds.push_back(report);
    if (on_round_) queue_->Post([this, report] { on_round_(report); });
    if (round_ >= options_.config.rounds) {
      lock.unlock();
      queue_->Post([this] { Finish(true, ""); });
      return;
    }
  }
  ++round_;
  pending_belief_.reset();
  query_ready_ = false;
  answer_.reset();
  round_start_ = std::chrono::steady_clock::now();
  const int round = round_;
  queue_->Post([this, round, belief] { BuildQuery(round, belief); });
}

void Designer::BuildQuery(int round, const Belief& belief) {
  try {
    backend_.BeginRound(options_.config.session_id, round);
    Query query = generator_.Generate(belief, round);
    const query_t message = ToMessage(query, stamper_.Make(options_.config.session_id, round));
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (finished_ || round != round_) return;
      query_ = std::move(query);
      query_ready_ = true;
    }
    transport_.Publish(channels::kQuery, message);
  } catch (const std::exception& e) {
    spdlog::error("{}: round {} failed: {}", options_.sender, round, e.what());
    Finish(false, "round " + std::to_string(round) + ": " + e.what());
  }
}

void Designer::Finish(bool completed, const std::string& detail) {
  int rounds_completed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    summary_.completed = completed;
    summary_.error = detail;
    rounds_completed = static_cast<int>(summary_.rounds.size());
  }
  cv_.notify_all();
  session_end_t end;
  end.header = stamper_.Make(options_.config.session_id, rounds_completed);
  end.why = completed ? session_end_t::WHY_COMPLETED : session_end_t::WHY_ABORTED;
  end.detail = detail;
  end.rounds_completed = rounds_completed;
  try {
    transport_.Publish(channels::kSessionEnd, end);
  } catch (const std::exception& e) {
    spdlog::error("{}: cannot publish the session end: {}", options_.sender, e.what());
  }
}

Designer::Summary Designer::Wait(int timeout_ms) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [this] { return finished_; })) {
    Summary s = summary_;
    s.completed = false;
    s.error = "timed out after " + std::to_string(timeout_ms) + " ms";
    return s;
  }
  // Let the last progress callbacks run before the caller reads the summary.
  lock.unlock();
  while (queue_->pending() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  lock.lock();
  return summary_;
}

}  // namespace cred
