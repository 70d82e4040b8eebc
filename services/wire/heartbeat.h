#pragma once
// The periodic HEARTBEAT every service publishes (heartbeat_t), from a thread
// of its own, so the designer can tell a dead or missing service from a slow
// one and name it (docs/protocol.md). The owner fills in what changes (state,
// session, pending requests) through a callback called before each beat.

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "services/wire/messages.h"
#include "services/wire/transport.h"

namespace cred {

class Heartbeater {
 public:
  struct Options {
    std::string role;    // kPlannerWorkerRole, kBeliefSamplerRole, ...
    std::string sender;  // the header's sender
    int period_ms = 200;
    std::string worker_id;    // planner workers only
    std::string domain;       // planner workers only
    std::string fingerprint;  // planner workers only
    std::string plan_url;     // planner workers only: where they take requests ("": here)

    // A service other than a planner worker.
    static Options Service(std::string role, std::string sender, int period_ms) {
      Options o;
      o.role = std::move(role);
      o.sender = std::move(sender);
      o.period_ms = period_ms;
      return o;
    }
  };
  // Called before each beat with the beat so far (header session "", state
  // idle, nothing pending); sets what the owner knows. Must not block.
  using Fill = std::function<void(heartbeat_t&)>;

  // Beats at once and then every period_ms until destroyed.
  Heartbeater(Transport& transport, Options options, Fill fill);
  // Stops the thread and publishes a last beat with STATE_STOPPING.
  ~Heartbeater();
  Heartbeater(const Heartbeater&) = delete;
  Heartbeater& operator=(const Heartbeater&) = delete;

 private:
  void Loop();
  void Beat(int8_t state_override);

  Transport& transport_;
  Options options_;
  Fill fill_;
  HeaderStamper stamper_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace cred
