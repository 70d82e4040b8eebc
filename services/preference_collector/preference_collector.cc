#include "services/preference_collector/preference_collector.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <iomanip>
#include <iostream>
#include <limits>

#include "common/session_config.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {

PreferenceCollector::PreferenceCollector(Transport& transport, Options options)
    : transport_(transport),
      options_(std::move(options)),
      stamper_(options_.sender),
      subscriptions_(transport) {
  if (!options_.in) options_.in = &std::cin;
  if (!options_.out) options_.out = &std::cout;
  queue_ = std::make_unique<WorkQueue>(options_.sender);
  subscriptions_.Add<session_start_t>(channels::kSessionStart,
                                      [this](const session_start_t& m) { OnSessionStart(m); });
  subscriptions_.Add<query_t>(channels::kQuery, [this](const query_t& m) { OnQuery(m); });
  subscriptions_.Add<session_end_t>(channels::kSessionEnd,
                                    [this](const session_end_t& m) { OnSessionEnd(m); });
  const auto beat = Heartbeater::Options::Service(kPreferenceCollectorRole, options_.sender,
                                                   options_.heartbeat_period_ms);
  heartbeat_ = std::make_unique<Heartbeater>(transport_, beat, [this](heartbeat_t& b) {
    std::lock_guard<std::mutex> lock(mutex_);
    b.header.session_id = session_id_;
    b.requests_handled = answered_;
  });
}

PreferenceCollector::~PreferenceCollector() {
  heartbeat_.reset();
  subscriptions_.Clear();
  queue_.reset();
}

int64_t PreferenceCollector::answered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return answered_;
}

int64_t PreferenceCollector::rejected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rejected_;
}

void PreferenceCollector::OnSessionStart(const session_start_t& start) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (start.header.session_id == session_id_) return;  // re-announcement
  if (!options_.session_filter.empty() && start.header.session_id != options_.session_filter) {
    return;
  }
  if (!session_id_.empty() && !session_ended_) {
    ++rejected_;  // bound to the session it answers until that one ends
    spdlog::debug("{}: ignoring SESSION_START of '{}' while answering '{}'", options_.sender,
                  start.header.session_id, session_id_);
    return;
  }
  std::string bad = CheckSender(start.header, channels::kSessionStart);
  if (bad.empty()) bad = MessageValidator().Check(start);
  if (!bad.empty()) {
    ++rejected_;
    spdlog::warn("{}: rejected {}: {}", options_.sender, channels::kSessionStart, bad);
    return;
  }
  if (options_.mode == Options::Mode::kSimulated) {
    try {
      CRED_CHECK_ARG(start.has_true_w, "a simulated user needs the session's ground-truth w");
      const SessionConfig config = SessionConfig::FromJson(nlohmann::json::parse(start.config_json));
      SimulatedUser::Options user;
      user.w = ToEigen(start.true_w);
      if (config.user.beta > 0) {
        user.rationality = SimulatedUser::Rationality::kBoltzmann;
        user.beta = config.user.beta;
      }
      user.seed = config.user.seed;
      user_ = std::make_unique<SimulatedUser>(user);
    } catch (const std::exception& e) {
      ++rejected_;
      spdlog::warn("{}: rejected session '{}': {}", options_.sender, start.header.session_id,
                   e.what());
      return;
    }
  }
  session_id_ = start.header.session_id;
  session_ended_ = false;
  feature_names_ = start.feature_names;
  validator_.set_session_id(session_id_);
  validator_.set_feature_dim(start.num_features);
  validator_.set_theta_dim(start.theta_dim);
  last_round_answered_ = 0;
  last_answer_.reset();
}

void PreferenceCollector::OnSessionEnd(const session_end_t& end) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (end.header.session_id == session_id_ && CheckSender(end.header, channels::kSessionEnd).empty() &&
      validator_.Check(end).empty()) {
    session_ended_ = true;
  }
}

void PreferenceCollector::OnQuery(const query_t& query) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (session_id_.empty()) {
    // Joining late (or restarted): the next SESSION_START announces the session.
    spdlog::debug("{}: QUERY of session '{}' before its SESSION_START", options_.sender,
                  query.header.session_id);
    return;
  }
  if (const std::string bad = CheckSender(query.header, channels::kQuery); !bad.empty()) {
    ++rejected_;
    spdlog::warn("{}: rejected {} (round {}): {}", options_.sender, channels::kQuery,
                 query.header.round, bad);
    return;
  }
  if (query.header.session_id == session_id_ && query.header.round <= last_round_answered_ &&
      query.header.round >= 1) {
    // A re-sent query: our answer may have been lost. Repeat it; a round
    // still being answered is ignored (the person is asked once).
    if (query.header.round == last_round_answered_ && last_answer_) {
      preference_t again = *last_answer_;
      again.header = stamper_.Make(session_id_, again.header.round);
      transport_.Publish(channels::kPreference, again);
    }
    return;
  }
  // Any later round: a restarted collector joins at the round that is open.
  std::string bad = CheckHeader(query.header, session_id_, last_round_answered_ + 1,
                                std::numeric_limits<int>::max());
  if (bad.empty()) bad = validator_.Check(query);
  if (bad.empty()) {
    try {
      FromMessage(query, static_cast<int>(feature_names_.size()));
    } catch (const std::exception& e) {
      bad = e.what();
    }
  }
  if (!bad.empty()) {
    ++rejected_;
    spdlog::warn("{}: rejected {} from '{}' (round {}): {}", options_.sender, channels::kQuery,
                 query.header.sender, query.header.round, bad);
    return;
  }
  last_round_answered_ = query.header.round;
  last_answer_.reset();
  queue_->Post([this, query] { Answer(query); });
}

std::optional<Answer> PreferenceCollector::AskPerson(const query_t& query) {
  std::ostream& out = *options_.out;
  out << "\nRound " << query.header.round << " (" << query.method << "): which do you prefer?\n";
  out << std::left << std::setw(14) << "feature" << std::right << std::setw(12) << "A"
      << std::setw(12) << "B" << "\n";
  for (size_t i = 0; i < feature_names_.size(); ++i) {
    out << std::left << std::setw(14) << feature_names_[i] << std::right << std::fixed
        << std::setprecision(3) << std::setw(12) << query.a.features[i] << std::setw(12)
        << query.b.features[i] << "\n";
  }
  for (;;) {
    out << "Answer A or B: " << std::flush;
    std::string line;
    if (!std::getline(*options_.in, line)) return std::nullopt;
    try {
      return ParseAnswer(line);
    } catch (const std::exception& e) {
      out << e.what() << "\n";
    }
  }
}

void PreferenceCollector::Answer(const query_t& query) {
  const auto start = std::chrono::steady_clock::now();
  std::optional<cred::Answer> answer;
  std::string source;
  if (options_.mode == Options::Mode::kSimulated) {
    std::lock_guard<std::mutex> lock(mutex_);  // OnSessionStart may replace the user
    if (!user_ || query.header.session_id != session_id_) return;
    answer = user_->Choose(query.header.round, ToEigen(query.a.features),
                           ToEigen(query.b.features));
    source = "simulated";
  } else {
    answer = AskPerson(query);
    source = "terminal";
    if (!answer) {
      spdlog::warn("{}: end of input; round {} stays unanswered", options_.sender,
                   query.header.round);
      return;
    }
  }
  preference_t p;
  p.header = stamper_.Make(query.header.session_id, query.header.round);
  p.answer = static_cast<int8_t>(AnswerSign(*answer));
  p.source = source;
  p.response_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (query.header.session_id != session_id_) return;
    if (query.header.round == last_round_answered_) last_answer_ = p;
    ++answered_;
  }
  transport_.Publish(channels::kPreference, p);
}

}  // namespace cred
