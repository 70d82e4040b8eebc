#pragma once
// Planner worker: stateless, any number, on any host. Executes the
// PLAN_REQUESTs addressed to its worker id (common/plan_job.h) and publishes
// PLAN_RESULTs where each request's reply_url says (the session transport
// when it names none); announces itself with HEARTBEATs so the designer knows it is
// alive, for which domain (and its fingerprint), and which requests it holds.
//
// A session whose SESSION_START announces another domain fingerprint (another
// map, model file or option) is refused: its requests get an error naming both
// fingerprints, logged once per session.
//
// Idempotent (docs/protocol.md): a request it is already planning is ignored;
// one it has answered recently gets the same result again (the result may have
// been lost); plans are deterministic, so any other request is simply planned.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <tuple>

#include "common/domain.h"
#include "services/wire/heartbeat.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/transport.h"
#include "services/wire/transport_pool.h"
#include "services/wire/work_queue.h"

namespace cred {

class PlannerWorker {
 public:
  struct Options {
    std::string worker_id = "worker-0";
    // Period of HEARTBEAT messages; the designer treats a worker silent for
    // several periods as gone (RemotePlanningBackend::Options).
    int heartbeat_period_ms = 200;
    // DomainFingerprint of the domain; computed from it when empty.
    std::string fingerprint;
    // A udpm:// URL to take PLAN_REQUESTs on instead of the session transport
    // (docs/pipeline.md, "Plan traffic"), announced in the heartbeats so the
    // designer sends them there; "": the session transport. A group and port
    // of its own spares every other process the wake-up for each request.
    std::string plan_url;
    // Results kept to answer a re-sent request at once.
    int result_cache_size = 64;
    // Benchmarking only (tools/bench-scaling.sh): > 0 makes each trajectory
    // of a request take this much wall time without using the CPU: the worker
    // plans for real (valid trajectories), then sleeps until that time has
    // passed. Meaningful only for plans faster than it.
    double sleep_plan_ms = 0.0;
  };

  // The domain must outlive the worker. Subscribes immediately; heartbeats
  // start at once.
  PlannerWorker(Transport& transport, const Domain& domain, Options options);
  ~PlannerWorker();
  PlannerWorker(const PlannerWorker&) = delete;
  PlannerWorker& operator=(const PlannerWorker&) = delete;

  int64_t requests_handled() const { return requests_handled_.load(); }
  int64_t requests_rejected() const { return requests_rejected_.load(); }
  int64_t results_repeated() const { return results_repeated_.load(); }
  const std::string& fingerprint() const { return options_.fingerprint; }

 private:
  // (session, designer instance, request id): request ids are the designer's.
  using RequestKey = std::tuple<std::string, int64_t, int64_t>;
  void OnRequest(const plan_request_t& request);
  void OnSessionStart(const session_start_t& start);
  // received: when OnRequest took it, so the result can report its queueing.
  void Execute(const plan_request_t& request, std::chrono::steady_clock::time_point received);
  // Where results for `reply_url` go: its transport, opened on first use,
  // or the session transport when it cannot be opened.
  Transport& ReplyTransport(const std::string& reply_url);

  Transport& transport_;
  const Domain& domain_;
  Options options_;
  HeaderStamper stamper_;
  TransportPool transports_;       // the session's, plan_url's and the reply URLs'
  Transport* requests_ = nullptr;  // where PLAN_REQUESTs come from
  std::atomic<int64_t> requests_handled_{0};
  std::atomic<int64_t> requests_rejected_{0};
  std::atomic<int64_t> results_repeated_{0};
  MessageValidator validator_;  // sizes, dimensions, finite values
  std::mutex mutex_;
  std::set<RequestKey> pending_;                 // queued or being planned
  std::map<RequestKey, plan_result_t> results_;  // recent results
  std::deque<RequestKey> result_order_;          // oldest first
  std::map<std::string, std::string> refused_;   // session → why (fingerprint mismatch)
  std::set<std::string> bad_reply_urls_;         // reply URLs that could not be opened (logged)
  SubscriptionId subscription_ = 0;
  SubscriptionId start_subscription_ = 0;
  std::unique_ptr<WorkQueue> queue_;
  std::unique_ptr<Heartbeater> heartbeat_;
};

}  // namespace cred
