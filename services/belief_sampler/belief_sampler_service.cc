#include "services/belief_sampler/belief_sampler_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "common/session_config.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {

BeliefSamplerService::BeliefSamplerService(Transport& transport, Options options)
    : transport_(transport),
      options_(std::move(options)),
      stamper_(options_.sender),
      subscriptions_(transport) {
  queue_ = std::make_unique<WorkQueue>(options_.sender);
  subscriptions_.Add<session_start_t>(channels::kSessionStart,
                                      [this](const session_start_t& m) { OnSessionStart(m); });
  subscriptions_.Add<query_t>(channels::kQuery, [this](const query_t& m) { OnQuery(m); });
  subscriptions_.Add<preference_t>(channels::kPreference,
                                   [this](const preference_t& m) { OnPreference(m); });
  subscriptions_.Add<history_t>(channels::kHistory, [this](const history_t& m) { OnHistory(m); });
  subscriptions_.Add<session_end_t>(channels::kSessionEnd,
                                    [this](const session_end_t& m) { OnSessionEnd(m); });
  const auto beat = Heartbeater::Options::Service(kBeliefSamplerRole, options_.sender,
                                                  options_.heartbeat_period_ms);
  heartbeat_ = std::make_unique<Heartbeater>(transport_, beat, [this](heartbeat_t& b) {
    std::lock_guard<std::mutex> lock(mutex_);
    b.header.session_id = session_id_;
    b.requests_handled = static_cast<int64_t>(answers_.size());
    b.state = queued_for_ != SIZE_MAX ? heartbeat_t::STATE_BUSY : heartbeat_t::STATE_IDLE;
  });
}

BeliefSamplerService::~BeliefSamplerService() {
  heartbeat_.reset();
  subscriptions_.Clear();
  queue_.reset();
}

int64_t BeliefSamplerService::rejected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rejected_;
}

int BeliefSamplerService::answers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(answers_.size());
}

void BeliefSamplerService::Reject(const char* channel, const header_t& header,
                                  const std::string& reason) {
  ++rejected_;
  spdlog::warn("{}: rejected {} from '{}' (session '{}', round {}): {}", options_.sender, channel,
               header.sender, header.session_id, header.round, reason);
}

void BeliefSamplerService::PublishBeliefLocked(size_t num_answers) {
  if (queued_for_ == num_answers) return;  // already on its way
  queued_for_ = num_answers;
  queue_->Post([this, num_answers] { SampleAndPublish(num_answers); });
}

void BeliefSamplerService::OnSessionStart(const session_start_t& start) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (const std::string bad = CheckSender(start.header, channels::kSessionStart); !bad.empty()) {
    return Reject(channels::kSessionStart, start.header, bad);
  }
  if (!options_.session_filter.empty() && start.header.session_id != options_.session_filter) {
    return Reject(channels::kSessionStart, start.header, "not the session this sampler serves");
  }
  if (start.header.session_id == session_id_) {
    binding_.Announced();
    // A re-announcement. When the designer waits for a belief: the one after
    // its answers if we hold them, else ours, so it sends what we lack.
    if (start.want_belief) {
      const size_t wanted = static_cast<size_t>(std::max(0, start.num_answers));
      PublishBeliefLocked(wanted <= answers_.size() ? wanted : answers_.size());
    }
    return;
  }
  if (!binding_.Free()) {
    ++rejected_;  // bound to the session it serves until that one ends
    spdlog::debug("{}: ignoring SESSION_START of '{}' while serving '{}'", options_.sender,
                  start.header.session_id, session_id_);
    return;
  }
  SessionConfig config;
  try {
    const std::string bad = MessageValidator().Check(start);
    CRED_CHECK_ARG(bad.empty(), bad);
    CRED_CHECK_ARG(start.num_features >= 1, "session has no features");
    config = SessionConfig::FromJson(nlohmann::json::parse(start.config_json));
  } catch (const std::exception& e) {
    return Reject(channels::kSessionStart, start.header, e.what());
  }
  session_id_ = start.header.session_id;
  binding_.Bind(session_id_);
  dim_ = start.num_features;
  validator_.set_session_id(session_id_);
  validator_.set_feature_dim(dim_);
  validator_.set_theta_dim(start.theta_dim);
  sampler_options_ = config.belief;
  seed_ = config.seed;
  queries_.clear();
  answers_.clear();
  cached_.reset();
  queued_for_ = SIZE_MAX;
  spdlog::info("{}: session '{}' (d = {}, S = {}; the designer holds {} answers)", options_.sender,
               session_id_, dim_, sampler_options_.num_samples, start.num_answers);
  PublishBeliefLocked(0);
}

void BeliefSamplerService::OnQuery(const query_t& query) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (session_id_.empty()) return;  // joining late: the next SESSION_START announces the session
  const int next_round = static_cast<int>(answers_.size()) + 1;
  if (query.header.session_id == session_id_ && query.header.round >= 1 &&
      query.header.round < next_round) {
    return;  // a re-sent query of a round already answered
  }
  std::string bad = CheckHeader(query.header, session_id_, next_round, next_round);
  if (bad.empty()) bad = CheckSender(query.header, channels::kQuery);
  if (bad.empty()) bad = validator_.Check(query);
  if (!bad.empty()) return Reject(channels::kQuery, query.header, bad);
  try {
    FromMessage(query, dim_);  // checks shape, dimension, finiteness
  } catch (const std::exception& e) {
    return Reject(channels::kQuery, query.header, e.what());
  }
  queries_[query.header.round] = {ToEigen(query.a.features), ToEigen(query.b.features)};
}

void BeliefSamplerService::OnPreference(const preference_t& preference) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (session_id_.empty()) return;  // joining late: the designer re-sends what we need
  const int next_round = static_cast<int>(answers_.size()) + 1;
  if (preference.header.session_id == session_id_ && preference.header.round < next_round &&
      preference.header.round >= 1) {
    return;  // a duplicate of an answer already used
  }
  std::string bad = CheckHeader(preference.header, session_id_, next_round, next_round);
  if (bad.empty()) bad = CheckSender(preference.header, channels::kPreference);
  if (bad.empty()) bad = validator_.Check(preference);
  if (!bad.empty()) return Reject(channels::kPreference, preference.header, bad);
  if (preference.answer == preference_t::WITHDRAWN) return;  // no answer: the designer ends the session
  auto q = queries_.find(next_round);
  if (q == queries_.end()) {
    // The designer re-sends the query, or the history, until we catch up.
    spdlog::info("{}: PREFERENCE of round {} before its QUERY; waiting for the designer's re-send",
                 options_.sender, next_round);
    return;
  }
  Preference p;
  try {
    p.answer = AnswerFromCode(preference.answer);
  } catch (const std::exception& e) {
    return Reject(channels::kPreference, preference.header, e.what());
  }
  p.phi_a = q->second.a;
  p.phi_b = q->second.b;
  answers_.push_back(std::move(p));
  queries_.erase(queries_.begin(), queries_.upper_bound(next_round));
  PublishBeliefLocked(answers_.size());
}

void BeliefSamplerService::OnSessionEnd(const session_end_t& end) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (end.header.session_id == session_id_ && CheckSender(end.header, channels::kSessionEnd).empty() &&
      validator_.Check(end).empty()) {
    binding_.End();
  }
}

void BeliefSamplerService::OnHistory(const history_t& history) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (history.header.session_id != session_id_ || session_id_.empty()) return;
  if (std::string bad = CheckSender(history.header, channels::kHistory);
      !bad.empty() || !(bad = validator_.Check(history)).empty()) {
    return Reject(channels::kHistory, history.header, bad);
  }
  const size_t before = answers_.size();
  bool changed = false;
  for (int i = 0; i < history.num_rounds; ++i) {
    const size_t index = static_cast<size_t>(history.first_round) - 1 + static_cast<size_t>(i);
    Preference p;
    p.answer = AnswerFromCode(history.answers[i]);
    p.phi_a = ToEigen(history.features_a[i]);
    p.phi_b = ToEigen(history.features_b[i]);
    if (index < answers_.size()) {
      const Preference& held = answers_[index];
      if (held.answer == p.answer && held.phi_a == p.phi_a && held.phi_b == p.phi_b) continue;
      // The designer's record of the session wins (it owns the round).
      spdlog::warn(
          "{}: round {} of the designer's history differs from the answer held; "
          "replacing rounds {}..{}",
          options_.sender, index + 1, index + 1, answers_.size());
      answers_.resize(index);
      cached_.reset();
    }
    if (index != answers_.size()) break;  // a gap: the rest comes in a later message
    answers_.push_back(std::move(p));
    changed = true;
  }
  if (changed || answers_.size() != before) {
    spdlog::info("{}: rebuilt {} answers from the designer's history", options_.sender,
                 answers_.size());
    queries_.erase(queries_.begin(), queries_.upper_bound(static_cast<int>(answers_.size())));
    PublishBeliefLocked(answers_.size());
  }
}

void BeliefSamplerService::SampleAndPublish(size_t num_answers) {
  std::vector<Preference> answers;
  BeliefSampler::Options options;
  std::string session;
  int dim = 0;
  std::optional<belief_t> cached;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queued_for_ == num_answers) queued_for_ = SIZE_MAX;
    if (num_answers > answers_.size()) return;
    session = session_id_;
    if (cached_ && cached_->num_answers == static_cast<int>(num_answers)) {
      cached = cached_;
    } else {
      answers.assign(answers_.begin(), answers_.begin() + num_answers);
      options = sampler_options_;
      options.seed = BeliefSeed(seed_, static_cast<int>(num_answers));
      dim = dim_;
    }
  }
  belief_t message;
  if (cached) {
    message = *cached;
    message.header = stamper_.Make(session, static_cast<int>(num_answers) + 1);
  } else {
    const auto start = std::chrono::steady_clock::now();
    const Belief belief = BeliefSampler(options).Sample(dim, answers);
    message = ToMessage(belief, stamper_.Make(session, static_cast<int>(num_answers) + 1));
    message.sampling_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (session != session_id_) return;  // a new session began meanwhile
    if (num_answers <= answers_.size()) cached_ = message;
  }
  transport_.Publish(channels::kBelief, message);
}

}  // namespace cred
