#pragma once
// Planner worker: stateless, any number, on any host. Executes the
// PLAN_REQUESTs addressed to its worker id (common/plan_job.h) and publishes
// PLAN_RESULTs; announces itself with HEARTBEATs so the designer knows it is
// alive and for which domain.

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/domain.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/transport.h"
#include "services/wire/work_queue.h"

namespace cred {

class PlannerWorker {
 public:
  struct Options {
    std::string worker_id = "worker-0";
    // Period of HEARTBEAT messages; the designer treats a worker silent for
    // several periods as gone (RemotePlanningBackend::Options).
    int heartbeat_period_ms = 200;
  };

  // The domain must outlive the worker. Subscribes immediately; heartbeats
  // start at once.
  PlannerWorker(Transport& transport, const Domain& domain, Options options);
  ~PlannerWorker();
  PlannerWorker(const PlannerWorker&) = delete;
  PlannerWorker& operator=(const PlannerWorker&) = delete;

  int64_t requests_handled() const { return requests_handled_.load(); }
  int64_t requests_rejected() const { return requests_rejected_.load(); }

 private:
  void OnRequest(const plan_request_t& request);
  void Execute(const plan_request_t& request);
  void HeartbeatLoop();
  void PublishHeartbeat(int8_t state);

  Transport& transport_;
  const Domain& domain_;
  Options options_;
  HeaderStamper stamper_;
  std::atomic<int64_t> requests_handled_{0};
  std::atomic<int64_t> requests_rejected_{0};
  std::atomic<bool> busy_{false};
  MessageValidator validator_;  // sizes, dimensions, finite values
  SubscriptionId subscription_ = 0;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stopping_ = false;
  std::unique_ptr<WorkQueue> queue_;
  std::thread heartbeat_thread_;
};

}  // namespace cred
