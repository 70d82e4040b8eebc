#pragma once
// The checks every handler makes before acting on a message: it belongs to
// our session, its round is not stale, dimensions agree with the session,
// values are finite and arrays of sane size. A failed check gives a reason;
// Accept() logs "rejected CRED_X from <sender>: <reason>" and the service
// keeps running.
//
//   MessageValidator validator({.session_id = id, .feature_dim = 4});
//   transport.Subscribe<belief_t>(channels::kBelief, [&](const belief_t& m, const RawView&) {
//     if (!validator.Accept(channels::kBelief, m)) return;
//     ...
//   });
//
// Round rule: a message whose header.round is below min_round() is stale.
// Session-level messages (session start and end) and heartbeats are not
// subject to it; heartbeats are not bound to a session either.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

#include "common/plan_job.h"
#include "services/wire/messages.h"

namespace cred {

// What a handler accepts at most; far above every configuration the paper
// uses, far below what would exhaust memory.
struct MessageLimits {
  int max_samples = 20000;           // belief samples
  int max_feature_dim = 32;          // dimension of w and Φ
  int max_theta_dim = 64;            // dimension of θ
  int max_weights = kMaxWeightsPerJob;
  int max_rollouts = kMaxRolloutsPerJob;
  int max_trajectories = kMaxRolloutsPerJob;  // in one plan result
  int max_points = kMaxMessageCount;          // path points or states of a trajectory
  size_t max_text_bytes = 1 << 20;            // config JSON, notes, error strings
};

class MessageValidator {
 public:
  struct Options {
    std::string session_id;  // accept only this session; "" accepts any
    int feature_dim = 0;     // required dimension of w and Φ; 0: not checked
    int theta_dim = 0;       // required dimension of θ; 0: not checked
    int min_round = 0;       // messages of earlier rounds are stale
    MessageLimits limits;
  };

  MessageValidator() : MessageValidator(Options()) {}
  explicit MessageValidator(Options options);

  // The expectations change as a session goes on; all setters and checks are
  // thread-safe.
  void set_session_id(const std::string& session_id);
  void set_feature_dim(int feature_dim);
  void set_theta_dim(int theta_dim);
  void set_min_round(int round);
  int min_round() const;
  std::string session_id() const;

  // "" when the message is acceptable, else the reason.
  std::string Check(const session_start_t& m) const;
  std::string Check(const belief_t& m) const;
  std::string Check(const plan_request_t& m) const;
  std::string Check(const plan_result_t& m) const;
  std::string Check(const query_t& m) const;
  std::string Check(const preference_t& m) const;
  std::string Check(const heartbeat_t& m) const;
  std::string Check(const round_t& m) const;
  std::string Check(const session_end_t& m) const;
  std::string Check(const ack_t& m) const;
  std::string Check(const history_t& m) const;

  // Check, and on failure log the rejection (spdlog warning) and count it.
  template <class T>
  bool Accept(const std::string& channel, const T& message) {
    const std::string reason = Check(message);
    if (reason.empty()) return true;
    LogRejection(channel, message.header.sender, reason);
    return false;
  }

  int64_t rejected() const { return rejected_.load(); }

  // A consistent copy of the current expectations.
  Options options() const;

 private:
  void LogRejection(const std::string& channel, const std::string& sender,
                    const std::string& reason);

  mutable std::mutex mutex_;
  Options options_;  // guarded by mutex_
  std::atomic<int64_t> rejected_{0};
};

}  // namespace cred
