#include "services/planner_worker/planner_worker.h"

#include <spdlog/spdlog.h>
#include <sys/prctl.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "common/domain_fingerprint.h"
#include "common/plan_job.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {

PlannerWorker::PlannerWorker(Transport& transport, const Domain& domain, Options options)
    : transport_(transport),
      domain_(domain),
      options_(std::move(options)),
      stamper_(options_.worker_id),
      transports_(transport) {
  CRED_CHECK_ARG(!options_.worker_id.empty(), "worker_id must not be empty");
  CRED_CHECK_ARG(options_.heartbeat_period_ms >= 10,
                 "heartbeat_period_ms must be >= 10, got " << options_.heartbeat_period_ms);
  CRED_CHECK_ARG(options_.result_cache_size >= 1,
                 "result_cache_size must be >= 1, got " << options_.result_cache_size);
  CRED_CHECK_ARG(std::isfinite(options_.sleep_plan_ms) && options_.sleep_plan_ms >= 0,
                 "sleep_plan_ms must be a finite number >= 0, got " << options_.sleep_plan_ms);
  CRED_CHECK_ARG(IsPlanUrl(options_.plan_url),
                 "plan_url '" << options_.plan_url
                              << "' is not a udpm:// URL (other processes could not reach it)");
  if (options_.fingerprint.empty()) options_.fingerprint = DomainFingerprint(domain_);
  validator_.set_feature_dim(domain_.feature_dim());
  validator_.set_theta_dim(domain_.parameter_space().dim());
  queue_ = std::make_unique<WorkQueue>(options_.worker_id);
  if (options_.sleep_plan_ms > 0) {
    // A sleeping plan takes what it says: without this its sleep overran by
    // up to the default 50 µs of timer slack, once per request, so a batch
    // in single-plan requests paid it per plan and a whole one once.
    queue_->Post([] { prctl(PR_SET_TIMERSLACK, 1000UL); });  // in ns
  }
  // Throws TransportError naming the URL when it cannot be opened.
  requests_ = &transports_.For(options_.plan_url);
  subscription_ = requests_->Subscribe<plan_request_t>(
      channels::kPlanRequest,
      [this](const plan_request_t& request, const RawView&) { OnRequest(request); });
  if (requests_ != &transport_) requests_->Start();
  start_subscription_ = transport_.Subscribe<session_start_t>(
      channels::kSessionStart,
      [this](const session_start_t& start, const RawView&) { OnSessionStart(start); });
  Heartbeater::Options beat;
  beat.role = kPlannerWorkerRole;
  beat.sender = options_.worker_id;
  beat.period_ms = options_.heartbeat_period_ms;
  beat.worker_id = options_.worker_id;
  beat.domain = domain_.name();
  beat.fingerprint = options_.fingerprint;
  beat.plan_url = options_.plan_url;
  heartbeat_ = std::make_unique<Heartbeater>(transport_, beat, [this](heartbeat_t& b) {
    std::lock_guard<std::mutex> lock(mutex_);
    b.state = pending_.empty() ? heartbeat_t::STATE_IDLE : heartbeat_t::STATE_BUSY;
    b.requests_handled = requests_handled_.load();
    for (const RequestKey& key : pending_) {
      if (b.pending.size() >= 4096) break;
      b.pending.push_back(std::get<2>(key));
    }
  });
}

PlannerWorker::~PlannerWorker() {
  transport_.Unsubscribe(start_subscription_);
  requests_->Unsubscribe(subscription_);
  queue_.reset();
  heartbeat_.reset();  // its last beat says STOPPING
}

void PlannerWorker::OnSessionStart(const session_start_t& start) {
  if (!CheckSender(start.header, channels::kSessionStart).empty()) return;
  if (start.domain != domain_.name() || start.fingerprint.empty() ||
      start.fingerprint == options_.fingerprint) {
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (refused_.count(start.header.session_id) || refused_.size() >= 64) return;
  const std::string why = "session '" + start.header.session_id + "' plans " + start.domain +
                          " with domain fingerprint " + start.fingerprint + ", this worker's is " +
                          options_.fingerprint +
                          " (another map, model file or domain option): not planning for it";
  spdlog::error("{}: {}", options_.worker_id, why);
  refused_[start.header.session_id] = why;
}

void PlannerWorker::OnRequest(const plan_request_t& request) {
  if (request.worker_id != options_.worker_id) return;  // another worker's job
  if (const std::string bad = CheckSender(request.header, channels::kPlanRequest); !bad.empty()) {
    ++requests_rejected_;
    spdlog::warn("{}: rejected plan request {}: {}", options_.worker_id, request.request_id, bad);
    return;
  }
  const RequestKey key{request.header.session_id, request.header.instance, request.request_id};
  std::lock_guard<std::mutex> lock(mutex_);
  if (pending_.count(key)) return;  // a re-send of what we are planning
  if (auto done = results_.find(key); done != results_.end()) {
    // A re-send of what we answered: the result was lost on the way.
    plan_result_t again = done->second;
    again.header = stamper_.Make(request.header.session_id, request.header.round);
    ++results_repeated_;
    ReplyTransport(request.reply_url).Publish(channels::kPlanResult, again);
    return;
  }
  pending_.insert(key);
  const auto received = std::chrono::steady_clock::now();
  queue_->Post([this, request, received] { Execute(request, received); });
}

void PlannerWorker::Execute(const plan_request_t& request,
                            std::chrono::steady_clock::time_point received) {
  const auto start = std::chrono::steady_clock::now();
  // Opened now, within the plan's time, not after it: the first result of
  // a session is as prompt as the others.
  Transport& reply_to = ReplyTransport(request.reply_url);
  plan_result_t result;
  result.queue_ms = std::chrono::duration<double, std::milli>(start - received).count();
  result.request_id = request.request_id;
  result.worker_id = options_.worker_id;
  try {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto refused = refused_.find(request.header.session_id);
      CRED_CHECK_ARG(refused == refused_.end(), refused->second);
    }
    CRED_CHECK_ARG(request.domain == domain_.name(),
                   "request is for domain '" << request.domain << "', this worker plans '"
                                             << domain_.name() << "'");
    const std::string bad = validator_.Check(request);
    CRED_CHECK_ARG(bad.empty(), bad);
    const PlanJob job = FromMessage(request);
    for (const Trajectory& t : ExecutePlanJob(domain_, job)) {
      result.trajectories.push_back(ToMessage(t));
    }
    if (options_.sleep_plan_ms > 0) {
      std::this_thread::sleep_until(
          start + std::chrono::duration<double, std::milli>(options_.sleep_plan_ms *
                                                            result.trajectories.size()));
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
  {
    const RequestKey key{request.header.session_id, request.header.instance, request.request_id};
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.erase(key);
    results_[key] = result;
    result_order_.push_back(key);
    while (static_cast<int>(result_order_.size()) > options_.result_cache_size) {
      results_.erase(result_order_.front());
      result_order_.pop_front();
    }
  }
  reply_to.Publish(channels::kPlanResult, result);
}

Transport& PlannerWorker::ReplyTransport(const std::string& reply_url) {
  // The designer hears results on the session transport as well, so a reply
  // URL that is not udpm:// or cannot be opened falls back to it.
  Transport* to = &transport_;
  if (!reply_url.empty() && IsPlanUrl(reply_url)) {
    try {
      to = &transports_.For(reply_url);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (bad_reply_urls_.size() < 16 && bad_reply_urls_.insert(reply_url).second) {
        spdlog::warn("{}: replying on the session transport: {}", options_.worker_id, e.what());
      }
    }
  }
  return *to;
}

}  // namespace cred
