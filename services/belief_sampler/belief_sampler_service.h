#pragma once
// Belief sampler service: owns the posterior over w. On SESSION_START it
// publishes the prior belief for round 1; on the PREFERENCE of round k (for
// the QUERY of round k it has seen) it re-samples given all k answers and
// publishes the BELIEF for round k + 1.
//
// Recovery (docs/protocol.md): the designer re-announces the session with the
// number of answers it holds and whether it waits for a belief. A sampler that
// holds at least as many answers (re)publishes the belief after that many
// (from its cache, or sampled again: beliefs are deterministic); one that holds
// fewer publishes the belief it has, which tells the designer where it stands,
// and the designer sends the missing answers as HISTORY. So a lost BELIEF, a
// lost QUERY or PREFERENCE, and a restarted sampler all heal.

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/belief.h"
#include "common/likelihood.h"
#include "services/wire/heartbeat.h"
#include "services/wire/session_binding.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/subscriptions.h"
#include "services/wire/transport.h"
#include "services/wire/work_queue.h"

namespace cred {

class BeliefSamplerService {
 public:
  struct Options {
    std::string sender = kBeliefSamplerSender;
    // Only this session is served; empty: the first SESSION_START heard,
    // until that session ends or falls silent (session_binding.h; another
    // session's announcements are ignored meanwhile, and counted).
    std::string session_filter;
    int heartbeat_period_ms = 500;
  };

  BeliefSamplerService(Transport& transport, Options options);
  ~BeliefSamplerService();
  BeliefSamplerService(const BeliefSamplerService&) = delete;
  BeliefSamplerService& operator=(const BeliefSamplerService&) = delete;

  int64_t rejected() const;
  // Answers held for the current session.
  int answers() const;

 private:
  void OnSessionStart(const session_start_t& start);
  void OnQuery(const query_t& query);
  void OnPreference(const preference_t& preference);
  void OnHistory(const history_t& history);
  void OnSessionEnd(const session_end_t& end);
  void Reject(const char* channel, const header_t& header, const std::string& reason);
  // Requires mutex_. Queues publishing the belief after num_answers answers.
  void PublishBeliefLocked(size_t num_answers);
  // On the work queue: samples given answers_[0..n) (or takes the cache) and publishes.
  void SampleAndPublish(size_t num_answers);

  Transport& transport_;
  Options options_;
  HeaderStamper stamper_;
  std::unique_ptr<WorkQueue> queue_;
  mutable std::mutex mutex_;
  std::string session_id_;
  SessionBinding binding_;  // which session is served, until it ends or falls silent
  int dim_ = 0;
  BeliefSampler::Options sampler_options_;
  uint64_t seed_ = 0;
  struct QueryFeatures {
    Eigen::VectorXd a, b;
  };
  std::map<int, QueryFeatures> queries_;  // round → its query's features (rounds not yet answered)
  std::vector<Preference> answers_;       // answers_[k] answers round k + 1
  std::optional<belief_t> cached_;        // the last belief published
  size_t queued_for_ = SIZE_MAX;          // num_answers of a belief queued, not yet published
  int64_t rejected_ = 0;
  MessageValidator validator_;  // sizes, dimensions, finite values
  Subscriptions subscriptions_;
  std::unique_ptr<Heartbeater> heartbeat_;  // last: stops first
};

}  // namespace cred
