#include "services/belief_sampler/belief_sampler_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "common/seed.h"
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
}

BeliefSamplerService::~BeliefSamplerService() {
  subscriptions_.Clear();
  queue_.reset();
}

int64_t BeliefSamplerService::rejected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rejected_;
}

void BeliefSamplerService::Reject(const char* channel, const header_t& header,
                                  const std::string& reason) {
  ++rejected_;
  spdlog::warn("{}: rejected {} from '{}' (session '{}', round {}): {}", options_.sender, channel,
               header.sender, header.session_id, header.round, reason);
}

void BeliefSamplerService::OnSessionStart(const session_start_t& start) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!options_.session_filter.empty() && start.header.session_id != options_.session_filter) {
    return Reject(channels::kSessionStart, start.header, "not the session this sampler serves");
  }
  if (start.header.session_id == session_id_) {
    // A re-announcement (the designer repeats it until it hears a belief):
    // publish the current belief again in case ours was lost.
    if (published_for_ != SIZE_MAX) {
      const size_t n = published_for_;
      published_for_ = SIZE_MAX;
      queue_->Post([this, n] { SampleAndPublish(n); });
    }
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
  dim_ = start.num_features;
  validator_.set_session_id(session_id_);
  validator_.set_feature_dim(dim_);
  validator_.set_theta_dim(start.theta_dim);
  sampler_options_ = config.belief;
  seed_ = config.seed;
  queries_.clear();
  answers_.clear();
  published_for_ = SIZE_MAX;
  spdlog::info("{}: session '{}' (d = {}, S = {})", options_.sender, session_id_, dim_,
               sampler_options_.num_samples);
  queue_->Post([this] { SampleAndPublish(0); });
}

void BeliefSamplerService::OnQuery(const query_t& query) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int next_round = static_cast<int>(answers_.size()) + 1;
  std::string bad = CheckHeader(query.header, session_id_, next_round, next_round);
  if (bad.empty()) bad = validator_.Check(query);
  if (!bad.empty()) return Reject(channels::kQuery, query.header, bad);
  try {
    FromMessage(query, dim_);  // checks shape, dimension, finiteness
  } catch (const std::exception& e) {
    return Reject(channels::kQuery, query.header, e.what());
  }
  queries_[query.header.round] = query;
}

void BeliefSamplerService::OnPreference(const preference_t& preference) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int next_round = static_cast<int>(answers_.size()) + 1;
  if (preference.header.session_id == session_id_ && preference.header.round < next_round &&
      preference.header.round >= 1) {
    return;  // a duplicate of an answer already used
  }
  std::string bad = CheckHeader(preference.header, session_id_, next_round, next_round);
  if (bad.empty()) bad = validator_.Check(preference);
  if (!bad.empty()) return Reject(channels::kPreference, preference.header, bad);
  auto q = queries_.find(next_round);
  if (q == queries_.end()) {
    return Reject(channels::kPreference, preference.header, "no query seen for this round");
  }
  Preference p;
  try {
    p.answer = AnswerFromCode(preference.answer);
  } catch (const std::exception& e) {
    return Reject(channels::kPreference, preference.header, e.what());
  }
  p.phi_a = ToEigen(q->second.a.features);
  p.phi_b = ToEigen(q->second.b.features);
  answers_.push_back(std::move(p));
  const size_t n = answers_.size();
  queue_->Post([this, n] { SampleAndPublish(n); });
}

void BeliefSamplerService::SampleAndPublish(size_t num_answers) {
  std::vector<Preference> answers;
  BeliefSampler::Options options;
  std::string session;
  int dim;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (num_answers > answers_.size() || published_for_ == num_answers) return;
    answers.assign(answers_.begin(), answers_.begin() + num_answers);
    options = sampler_options_;
    options.seed = DeriveSeed(seed_, 0xBE11EF00u + num_answers);
    session = session_id_;
    dim = dim_;
  }
  const auto start = std::chrono::steady_clock::now();
  const Belief belief = BeliefSampler(options).Sample(dim, answers);
  belief_t message = ToMessage(belief, stamper_.Make(session, static_cast<int>(num_answers) + 1));
  message.sampling_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (session != session_id_) return;  // a new session began meanwhile
    published_for_ = num_answers;
  }
  transport_.Publish(channels::kBelief, message);
}

}  // namespace cred
