#pragma once
// Designer service (environment designer + query generator): owns the round.
// Announces the session, and for each BELIEF of round k builds the query of
// round k with the session's method (common/query_generator.h) and publishes
// it; when the answer is in and the updated belief arrives it publishes the
// ROUND record (with the reward accuracy when the true w is known) and goes
// on, until the last round, then SESSION_END.
//
// The round protocol under loss and restarts (docs/protocol.md): the designer
// re-publishes whatever it waits for, with back-off — SESSION_START (all
// session long, faster while it waits for a belief or the recorder), the open
// QUERY until its answer comes, every ROUND and the SESSION_END until the
// recorder acknowledges them — and sends a lagging belief sampler the answers
// it lacks (HISTORY). It names the service that does not answer after
// report_after_ms and ends the session as aborted, with the reason, after
// deadline_ms. A session is complete only when the recorder has acknowledged
// every round and its end.

#include <Eigen/Core>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/accuracy.h"
#include "common/domain.h"
#include "common/query_generator.h"
#include "common/session_config.h"
#include "common/session_store.h"
#include "services/designer/query_speculation.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/subscriptions.h"
#include "services/wire/transport.h"
#include "services/wire/work_queue.h"

namespace cred {

class Designer {
 public:
  struct RoundReport {
    int round = 0;
    Query query;
    int answer = 0;               // +1 A, −1 B
    Eigen::VectorXd belief_mean;  // after the answer
    std::optional<double> accuracy;
    std::optional<double> trajectory_accuracy;  // known when accuracy is
    double wall_ms = 0.0;
    double response_ms = 0.0;   // the answerer's, as its PREFERENCE says
    std::string answer_source;  // "simulated", "terminal", "web"
  };

  struct Options {
    SessionConfig config;  // its user.w, when set, is the ground truth for accuracy
    std::string sender = kDesignerSender;
    // DomainFingerprint of the domain, announced so services can check they
    // loaded the same one; computed when empty.
    std::string fingerprint;
    // A message waited for is re-sent after retry_ms, then after twice as
    // long, up to max_retry_ms between re-sends.
    int retry_ms = 100;
    int max_retry_ms = 1000;
    // SESSION_START is re-published at least this often for the whole
    // session, so restarted services rejoin.
    int announce_period_ms = 1000;
    // After this long without progress the designer warns, naming the
    // service it waits for; again every report_after_ms.
    int report_after_ms = 3000;
    // After this long without progress from a service that is needed (and,
    // for answers, a preference collector that has fallen silent too) the
    // session ends as aborted with the reason. 0: never.
    int deadline_ms = 60000;
    // An unanswered query ends the session as aborted after this long even
    // while the collector is alive. 0: no limit (a person may think).
    int answer_timeout_ms = 0;
    // Rounds are done only when the recorder acknowledges them, and the
    // first round waits for its acknowledgement of the session.
    bool require_recorder = true;
    // At most this many completed rounds may wait for the recorder's
    // acknowledgement before the next round starts.
    int max_unacknowledged_rounds = 4;
    // Rounds already done (cred run --resume): the session goes on from the
    // round after them, and a belief sampler that lacks them gets them.
    std::vector<RoundReport> resume;
    // Keep the trajectories' paths and states in Summary::rounds; without,
    // only their features stay (what HISTORY needs), so a long session's
    // designer does not grow with the rounds (the recorder has them).
    bool summary_keeps_paths = true;
    // While a query waits for its answer, prepare the next round's query
    // for both answers (services/designer/query_speculation.h), so it goes
    // out as soon as the belief after the real answer arrives.
    bool speculate = false;
  };

  struct Summary {
    bool completed = false;
    bool interrupted = false;  // ended by Interrupt()
    std::string error;         // why the session was aborted or interrupted, if it was
    std::vector<RoundReport> rounds;
    // From each answer to the next query's publication (rounds 2..N).
    std::vector<double> next_query_ms;
    QuerySpeculation::Stats speculation;  // zeros without Options::speculate
  };

  // The rounds of a stored session as the designer reports them: what
  // Options::resume takes (cred run --resume).
  static std::vector<RoundReport> ReportsFromStore(const std::vector<RoundRecord>& rounds);

  // Domain and backend must outlive the designer. on_round is called (from
  // the designer's thread) after each completed round.
  Designer(Transport& transport, const Domain& domain, PlanningBackend& backend, Options options,
           std::function<void(const RoundReport&)> on_round = {});
  ~Designer();
  Designer(const Designer&) = delete;
  Designer& operator=(const Designer&) = delete;

  // Announces the session; rounds follow as messages arrive.
  void Start();
  // Ends the session as interrupted (resumable), e.g. on SIGINT; the recorder
  // is told, waiting for its acknowledgement up to deadline_ms.
  void Interrupt(const std::string& why);
  // Blocks until the session completed or was aborted, or timeout_ms passed
  // (then Summary::completed is false and error says so).
  Summary Wait(int timeout_ms);

  int64_t rejected() const;

 private:
  using Clock = std::chrono::steady_clock;
  enum class Phase {
    kStarting,  // waiting for the recorder's acknowledgement of SESSION_START
    kBelief,    // waiting for the belief after round_ answers
    kBuilding,  // building query round_
    kAnswer,    // query round_ is out, waiting for its answer
    kRecorder,  // round_ done, waiting for the recorder before the next round
    kEnding,    // SESSION_END out, waiting for its acknowledgement
    kDone,      // the Summary is final; the watchdog stops
  };
  struct Unacknowledged {
    round_t round;
    query_t query;
    Clock::time_point sent;
    int retries = 0;
  };

  void OnBelief(const belief_t& belief);
  void OnPreference(const preference_t& preference);
  void OnAck(const ack_t& ack);
  void OnHeartbeat(const heartbeat_t& beat);
  // Require mutex_.
  void HandleBelief(const belief_t& belief);
  void StartRound(const Belief& belief);
  void SetPhase(Phase phase);
  void SendHistory(int from_answer);
  void EndLocked(int8_t why, const std::string& detail);
  // Ends the session completed when every round is held already; true then.
  bool AllRoundsHeldLocked();
  void Reject(const char* channel, const header_t& header, const std::string& reason);
  session_start_t AnnouncementLocked();
  void Watchdog();
  // What is waited for and who is responsible, for reports; "" when nothing.
  std::string WaitingForLocked(Clock::time_point now, bool* responsible_alive) const;
  int RetryInterval(int retries) const;
  // On the work queue.
  void BuildQuery(int round, const Belief& belief);

  Transport& transport_;
  const Domain& domain_;
  PlanningBackend& backend_;
  Options options_;
  std::function<void(const RoundReport&)> on_round_;
  HeaderStamper stamper_;
  QueryGenerator generator_;
  std::optional<RewardAccuracy> accuracy_;
  std::optional<TrajectoryAccuracy> trajectory_accuracy_;
  std::unique_ptr<QuerySpeculation> speculation_;  // with Options::speculate
  std::unique_ptr<WorkQueue> queue_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  Phase phase_ = Phase::kStarting;
  Clock::time_point phase_since_;
  int round_ = 0;  // the round whose query is out or being built (0: none yet)
  Query query_;
  query_t query_message_;
  std::optional<int> answer_;
  preference_t answer_message_{};  // the PREFERENCE that gave answer_
  Clock::time_point answered_at_;  // when answer_ arrived
  std::optional<belief_t> pending_belief_;  // arrived before its round's answer or acknowledgement
  std::optional<Belief> next_belief_;       // kRecorder: opens the next round
  Clock::time_point round_start_;
  std::map<int, Unacknowledged> unacknowledged_;  // round → its ROUND and QUERY
  session_end_t end_message_{};
  bool end_acknowledged_ = false;
  bool started_ = false;
  Summary summary_;
  int64_t rejected_ = 0;
  // Re-send bookkeeping.
  Clock::time_point last_announce_;
  Clock::time_point last_resend_;
  int resends_ = 0;        // of the open QUERY or the SESSION_END, this phase
  int announcements_ = 0;  // eager SESSION_STARTs, this phase
  Clock::time_point last_history_;
  Clock::time_point last_report_;
  std::map<std::string, Clock::time_point> heard_role_;  // role → last heartbeat
  std::thread watchdog_;
  MessageValidator validator_;   // sizes, dimensions, finite values
  Subscriptions subscriptions_;  // last: unsubscribed first
};

}  // namespace cred
