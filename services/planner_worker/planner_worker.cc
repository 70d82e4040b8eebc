#include "services/planner_worker/planner_worker.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "common/plan_job.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {

PlannerWorker::PlannerWorker(Transport& transport, const Domain& domain, Options options)
    : transport_(transport),
      domain_(domain),
      options_(std::move(options)),
      stamper_(options_.worker_id) {
  CRED_CHECK_ARG(!options_.worker_id.empty(), "worker_id must not be empty");
  CRED_CHECK_ARG(options_.heartbeat_period_ms >= 10,
                 "heartbeat_period_ms must be >= 10, got " << options_.heartbeat_period_ms);
  validator_.set_feature_dim(domain_.feature_dim());
  validator_.set_theta_dim(domain_.parameter_space().dim());
  queue_ = std::make_unique<WorkQueue>(options_.worker_id);
  subscription_ = transport_.Subscribe<plan_request_t>(
      channels::kPlanRequest,
      [this](const plan_request_t& request, const RawView&) { OnRequest(request); });
  heartbeat_thread_ = std::thread([this] { HeartbeatLoop(); });
}

PlannerWorker::~PlannerWorker() {
  transport_.Unsubscribe(subscription_);
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  heartbeat_thread_.join();
  queue_.reset();
  try {
    PublishHeartbeat(heartbeat_t::STATE_STOPPING);
  } catch (const std::exception& e) {
    spdlog::warn("{}: could not announce stopping: {}", options_.worker_id, e.what());
  }
}

void PlannerWorker::OnRequest(const plan_request_t& request) {
  if (request.worker_id != options_.worker_id) return;  // another worker's job
  queue_->Post([this, request] { Execute(request); });
}

void PlannerWorker::Execute(const plan_request_t& request) {
  busy_ = true;
  const auto start = std::chrono::steady_clock::now();
  plan_result_t result;
  result.request_id = request.request_id;
  result.worker_id = options_.worker_id;
  try {
    CRED_CHECK_ARG(request.domain == domain_.name(),
                   "request is for domain '" << request.domain << "', this worker plans '"
                                             << domain_.name() << "'");
    const std::string bad = validator_.Check(request);
    CRED_CHECK_ARG(bad.empty(), bad);
    const PlanJob job = FromMessage(request);
    for (const Trajectory& t : ExecutePlanJob(domain_, job)) {
      result.trajectories.push_back(ToMessage(t));
    }
    ++requests_handled_;
  } catch (const std::exception& e) {
    // The designer learns why; the worker keeps serving.
    result.trajectories.clear();
    result.error = e.what();
    ++requests_rejected_;
    spdlog::warn("{}: rejected plan request {} of session '{}': {}", options_.worker_id,
                 request.request_id, request.header.session_id, e.what());
  }
  result.num_trajectories = MessageCount(result.trajectories.size(), "trajectories");
  result.plan_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  result.header = stamper_.Make(request.header.session_id, request.header.round);
  transport_.Publish(channels::kPlanResult, result);
  busy_ = false;
}

void PlannerWorker::PublishHeartbeat(int8_t state) {
  heartbeat_t beat;
  beat.header = stamper_.Make("", 0);
  beat.worker_id = options_.worker_id;
  beat.domain = domain_.name();
  beat.state = state;
  beat.requests_handled = requests_handled_.load();
  transport_.Publish(channels::kHeartbeat, beat);
}

void PlannerWorker::HeartbeatLoop() {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  while (!stopping_) {
    lock.unlock();
    try {
      PublishHeartbeat(busy_ ? heartbeat_t::STATE_BUSY : heartbeat_t::STATE_IDLE);
    } catch (const std::exception& e) {
      spdlog::warn("{}: heartbeat failed: {}", options_.worker_id, e.what());
    }
    lock.lock();
    stop_cv_.wait_for(lock, std::chrono::milliseconds(options_.heartbeat_period_ms),
                      [this] { return stopping_; });
  }
}

}  // namespace cred
