#pragma once
// Designer service (environment designer + query generator): owns the round.
// Announces the session, and for each BELIEF of round k builds the query of
// round k with the session's method (common/query_generator.h) and publishes
// it; when the answer is in and the updated belief arrives it publishes the
// ROUND record (with the reward accuracy when the true w is known) and goes
// on, until the last round, then SESSION_END.

#include <Eigen/Core>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/accuracy.h"
#include "common/query_generator.h"
#include "common/session_config.h"
#include "common/domain.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/subscriptions.h"
#include "services/wire/transport.h"
#include "services/wire/work_queue.h"

namespace cred {

class Designer {
 public:
  struct Options {
    SessionConfig config;  // its user.w, when set, is the ground truth for accuracy
    std::string sender = "designer";
    // SESSION_START is repeated at this period until the first belief comes
    // back (services may start after the designer on udpm).
    int announce_period_ms = 500;
  };

  struct RoundReport {
    int round = 0;
    Query query;
    int answer = 0;  // +1 A, −1 B
    Eigen::VectorXd belief_mean;  // after the answer
    std::optional<double> accuracy;
    double wall_ms = 0.0;
  };

  struct Summary {
    bool completed = false;
    std::string error;  // why the session was aborted, if it was
    std::vector<RoundReport> rounds;
  };

  // Domain and backend must outlive the designer. on_round is called (from
  // the designer's thread) after each completed round.
  Designer(Transport& transport, const Domain& domain, PlanningBackend& backend, Options options,
           std::function<void(const RoundReport&)> on_round = {});
  ~Designer();
  Designer(const Designer&) = delete;
  Designer& operator=(const Designer&) = delete;

  // Announces the session; rounds follow as messages arrive.
  void Start();
  // Blocks until the session completed or was aborted, or timeout_ms passed
  // (then Summary::completed is false and error says so).
  Summary Wait(int timeout_ms);

  int64_t rejected() const;

 private:
  void OnBelief(const belief_t& belief);
  void OnPreference(const preference_t& preference);
  // Requires mutex_ (held by lock, which it may release).
  void HandleBelief(const belief_t& belief, std::unique_lock<std::mutex>& lock);
  void Reject(const char* channel, const header_t& header, const std::string& reason);
  void Announce();
  void AnnounceLoop();
  // On the work queue.
  void BuildQuery(int round, const Belief& belief);
  void Finish(bool completed, const std::string& detail);

  Transport& transport_;
  const Domain& domain_;
  PlanningBackend& backend_;
  Options options_;
  std::function<void(const RoundReport&)> on_round_;
  HeaderStamper stamper_;
  QueryGenerator generator_;
  std::optional<RewardAccuracy> accuracy_;
  std::unique_ptr<WorkQueue> queue_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  int round_ = 0;  // the round whose query is out (0: none yet)
  bool query_ready_ = false;
  Query query_;
  std::optional<int> answer_;
  std::optional<belief_t> pending_belief_;  // arrived before its round's answer
  std::chrono::steady_clock::time_point round_start_;
  bool started_ = false;
  bool heard_belief_ = false;
  bool finished_ = false;
  Summary summary_;
  int64_t rejected_ = 0;
  std::thread announce_thread_;
  MessageValidator validator_;  // sizes, dimensions, finite values
  Subscriptions subscriptions_;  // last: unsubscribed first
};

}  // namespace cred
