#include "services/designer/remote_planning_backend.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <set>
#include <stdexcept>

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {

RemotePlanningBackend::RemotePlanningBackend(Transport& transport, Options options)
    : transport_(transport),
      options_(std::move(options)),
      stamper_(options_.sender),
      transports_(transport),
      next_request_id_((ProcessInstance() & 0x7fffffff) << 20) {
  CRED_CHECK_ARG(!options_.domain.empty(), "the backend needs the session's domain name");
  CRED_CHECK_ARG(options_.report_after_ms >= 10,
                 "report_after_ms must be >= 10, got " << options_.report_after_ms);
  CRED_CHECK_ARG(options_.worker_timeout_ms >= 50,
                 "worker_timeout_ms must be >= 50, got " << options_.worker_timeout_ms);
  CRED_CHECK_ARG(IsPlanUrl(options_.plan_url),
                 "plan_url '" << options_.plan_url
                              << "' is not a udpm:// URL (workers could not reply there)");
  heartbeat_sub_ = transport_.Subscribe<heartbeat_t>(
      channels::kHeartbeat, [this](const heartbeat_t& b, const RawView&) { OnHeartbeat(b); });
  result_sub_ = transport_.Subscribe<plan_result_t>(
      channels::kPlanResult, [this](const plan_result_t& r, const RawView&) { OnResult(r); });
  // Results on plan_url as well: the requests name it as their reply URL,
  // and a worker falls back to the session transport when it cannot reach it.
  results_ = &transports_.For(options_.plan_url);
  if (results_ != &transport_) {
    plan_result_sub_ = results_->Subscribe<plan_result_t>(
        channels::kPlanResult, [this](const plan_result_t& r, const RawView&) { OnResult(r); });
    results_->Start();
  }
}

RemotePlanningBackend::~RemotePlanningBackend() {
  transport_.Unsubscribe(heartbeat_sub_);
  transport_.Unsubscribe(result_sub_);
  if (results_ != &transport_) results_->Unsubscribe(plan_result_sub_);
}

void RemotePlanningBackend::BeginRound(const std::string& session_id, int round) {
  std::lock_guard<std::mutex> lock(mutex_);
  session_id_ = session_id;
  round_ = round;
}

void RemotePlanningBackend::OnHeartbeat(const heartbeat_t& beat) {
  if (beat.role != kPlannerWorkerRole || beat.worker_id.empty()) return;
  if (!validator_.Check(beat).empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (beat.domain != options_.domain) {
    mismatched_[beat.worker_id] = "plans domain '" + beat.domain + "'";
    return;
  }
  if (!options_.fingerprint.empty() && beat.fingerprint != options_.fingerprint) {
    if (!mismatched_.count(beat.worker_id)) {
      spdlog::warn("planner worker '{}' plans {} with domain fingerprint {}, this session's is {} "
                   "(another map, model file or domain config?): it gets no work",
                   beat.worker_id, beat.domain, beat.fingerprint, options_.fingerprint);
    }
    mismatched_[beat.worker_id] = "plans '" + beat.domain + "' with domain fingerprint " +
                                  beat.fingerprint + ", the session's is " + options_.fingerprint;
    return;
  }
  if (const auto u = unreachable_.find(beat.worker_id);
      u != unreachable_.end() && u->second.first == beat.plan_url) {
    mismatched_[beat.worker_id] = u->second.second;
    return;
  }
  mismatched_.erase(beat.worker_id);
  const int64_t now = NowUtime();
  if (beat.state == heartbeat_t::STATE_STOPPING) {
    last_heard_utime_.erase(beat.worker_id);
    cv_.notify_all();
    return;
  }
  // Receive time, not the sender's clock: hosts' clocks may disagree.
  last_heard_utime_[beat.worker_id] = now;
  if (std::string& url = plan_url_[beat.worker_id]; url != beat.plan_url) {
    url = beat.plan_url;
    // Opened when announced, not at the first request (tens to hundreds of
    // µs each): a session's first requests go out as fast as the others.
    // Should it fail, Send() says so and gives the worker no work. ("" is
    // the session transport, open already.)
    try {
      transports_.For(url);
    } catch (const std::exception&) {
    }
  }
  auto [known, first] = instance_.try_emplace(beat.worker_id, beat.header.instance);
  const bool restarted = !first && known->second != beat.header.instance;
  known->second = beat.header.instance;
  const std::set<int64_t> held(beat.pending.begin(), beat.pending.end());
  int lost = 0;
  for (auto& [id, p] : pending_) {
    if (p.done || p.worker_id != beat.worker_id) continue;
    if (restarted) {
      p.absent_beats = 2;
    } else if (held.count(id)) {
      p.absent_beats = 0;
    } else if (now - p.sent_utime > 20000) {  // the beat was built after the request arrived
      ++p.absent_beats;
    }
    lost += p.absent_beats >= 2;
  }
  if (restarted) {
    spdlog::warn("planner worker '{}' restarted (new process instance); re-sending its {} "
                 "outstanding requests",
                 beat.worker_id, lost);
  }
  cv_.notify_all();
}

void RemotePlanningBackend::OnResult(const plan_result_t& result) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (result.header.session_id != session_id_) return;  // another session's designer
  if (result.header.sender != result.worker_id || !instance_.count(result.worker_id) ||
      instance_[result.worker_id] != result.header.instance) {
    // Only a worker that announced itself (this process instance) may return plans.
    spdlog::warn("rejected {} from '{}' for request {}: not a registered planner worker",
                 channels::kPlanResult, result.header.sender, result.request_id);
    return;
  }
  if (!result.worker_id.empty()) last_heard_utime_[result.worker_id] = NowUtime();
  auto it = pending_.find(result.request_id);
  if (it == pending_.end() || it->second.done) {
    // Another worker answered first, or a request of an earlier Run().
    ++stats_.duplicates_dropped;
    return;
  }
  if (const std::string bad = validator_.Check(result); !bad.empty()) {
    // Rejected; Run() sends the request to another worker.
    spdlog::warn("rejected {} from '{}' for request {}: {}", channels::kPlanResult,
                 result.worker_id, result.request_id, bad);
    it->second.worker_id.clear();
    cv_.notify_all();
    return;
  }
  Pending& p = it->second;
  ++stats_.results_received;
  p.done = true;
  p.plan_ms = result.plan_ms;  // the validator checked both are finite and >= 0
  p.queue_ms = result.queue_ms;
  if (!result.trajectories.empty()) {
    const double sample = p.plan_ms / static_cast<double>(result.trajectories.size());
    ms_per_trajectory_ = ms_per_trajectory_ < 0 ? sample : 0.8 * ms_per_trajectory_ + 0.2 * sample;
  }
  if (!result.error.empty()) {
    p.error = result.worker_id + ": " + result.error;
  } else {
    try {
      for (const auto& t : result.trajectories) p.trajectories.push_back(FromMessage(t));
      const size_t expected = static_cast<size_t>(PlanJobSize(p.job));
      CRED_CHECK_ARG(p.trajectories.size() == expected,
                     "result has " << p.trajectories.size() << " trajectories, expected "
                                   << expected);
    } catch (const std::exception& e) {
      p.error = result.worker_id + " sent a malformed result: " + e.what();
    }
  }
  cv_.notify_all();
}

std::vector<std::string> RemotePlanningBackend::LiveWorkersLocked() const {
  const int64_t now = NowUtime();
  std::vector<std::string> live;
  for (const auto& [id, heard] : last_heard_utime_) {
    if (now - heard <= int64_t{options_.worker_timeout_ms} * 1000) live.push_back(id);
  }
  return live;  // std::map keeps them sorted
}

std::vector<std::string> RemotePlanningBackend::LiveWorkers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return LiveWorkersLocked();
}

std::vector<std::string> RemotePlanningBackend::MismatchedWorkers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& [id, why] : mismatched_) out.push_back(id + " " + why);
  return out;
}

std::string RemotePlanningBackend::NoWorkerReasonLocked(int waited_ms) const {
  std::string reason = "no planner worker for domain '" + options_.domain + "'";
  if (!options_.fingerprint.empty()) reason += " with fingerprint " + options_.fingerprint;
  reason += " has sent a heartbeat within " + std::to_string(waited_ms) + " ms";
  if (!mismatched_.empty()) {
    reason += "; heard, but not usable:";
    for (const auto& [id, why] : mismatched_) reason += " " + id + " " + why + ";";
    reason.pop_back();
  }
  return reason;
}

bool RemotePlanningBackend::WaitForWorkers(int count, int timeout_ms) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                      [&] { return static_cast<int>(LiveWorkersLocked().size()) >= count; });
}

RemotePlanningBackend::Stats RemotePlanningBackend::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void RemotePlanningBackend::Send(int64_t request_id, Pending& pending) {
  pending.sent_utime = NowUtime();
  pending.absent_beats = 0;
  ++pending.sends;
  plan_request_t message =
      ToMessage(pending.job, stamper_.Make(session_id_, round_), request_id, pending.worker_id,
                options_.domain);
  message.reply_url = options_.plan_url;
  const std::string& url = plan_url_[pending.worker_id];
  Transport* to = &transport_;
  try {
    to = &transports_.For(url);
  } catch (const std::exception& e) {
    // The worker is unreachable: no more work for it; CollectLocked re-assigns.
    const std::string why = "announces a plan URL that cannot be opened: " + std::string(e.what());
    std::pair<std::string, std::string>& known = unreachable_[pending.worker_id];
    if (known.first != url || known.second.empty()) {  // logged once per worker and URL
      spdlog::error("planner worker '{}' gets no work: its plan URL: {}", pending.worker_id,
                    e.what());
    }
    mismatched_[pending.worker_id] = why;
    known = {url, why};
    last_heard_utime_.erase(pending.worker_id);
    return;
  }
  to->Publish(channels::kPlanRequest, message);
}

int RemotePlanningBackend::HearersLocked(const std::vector<std::string>& workers) const {
  std::map<std::string, int> per_url;
  int most = 1;
  for (const std::string& worker : workers) {
    const auto it = plan_url_.find(worker);
    most = std::max(most, ++per_url[it == plan_url_.end() ? std::string() : it->second]);
  }
  return most;
}

std::vector<std::string> RemotePlanningBackend::AwaitWorkersLocked(
    std::unique_lock<std::mutex>& lock) {
  for (int waited = 0; LiveWorkersLocked().empty();) {
    const int step = std::min(options_.report_after_ms, options_.no_worker_timeout_ms - waited);
    if (step <= 0 || !cv_.wait_for(lock, std::chrono::milliseconds(step),
                                   [&] { return !LiveWorkersLocked().empty(); })) {
      waited += std::max(step, 0);
      if (waited >= options_.no_worker_timeout_ms) {
        throw std::runtime_error(NoWorkerReasonLocked(waited));
      }
      spdlog::warn("designer: round {}: {}; still waiting", round_, NoWorkerReasonLocked(waited));
    }
  }
  return LiveWorkersLocked();
}

double RemotePlanningBackend::ExpectedMsLocked(const PlanJob& job) const {
  if (ms_per_trajectory_ < 0) return -1.0;
  return ms_per_trajectory_ * PlanJobSize(job);
}

int RemotePlanningBackend::SharesLocked(double expected_ms, int jobs, int workers) const {
  if (options_.min_part_ms <= 0 || ms_per_trajectory_ < 0) return workers;
  return std::clamp(static_cast<int>(expected_ms / options_.min_part_ms),
                    std::max(1, std::min(jobs, workers)), workers);
}

int RemotePlanningBackend::PiecesLocked(const PlanJob& job, int workers) const {
  const int pieces = std::min(std::max(PlanJobSize(job), 1), workers);
  if (options_.min_part_ms <= 0 || ms_per_trajectory_ < 0) return pieces;
  return std::clamp(static_cast<int>(ExpectedMsLocked(job) / options_.min_part_ms), 1, pieces);
}

void RemotePlanningBackend::DispatchLocked(size_t job, PlanJob piece, const std::string& worker,
                                           std::vector<Part>* parts) {
  const int64_t id = next_request_id_++;
  // A worker plans its requests one after another: this one's result is due
  // after those still outstanding there, or a streamed batch's later pieces
  // would all look lost and go out again.
  int64_t ahead = 0;
  for (const auto& [other, q] : pending_) {
    if (!q.done && q.worker_id == worker) ahead += PlanJobSize(q.job);
  }
  Pending& p = pending_[id];
  p.job = std::move(piece);
  p.trajectories_due = ahead + PlanJobSize(p.job);
  p.worker_id = worker;
  parts->push_back({job, id});
  Send(id, p);
  ++stats_.requests_sent;
}

std::vector<std::vector<Trajectory>> RemotePlanningBackend::Run(const std::vector<PlanJob>& jobs) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  // The batch's trajectories are shared as evenly as they go among the live
  // workers (whole jobs would leave some workers planning twice as long as
  // others), but work smaller than min_part_ms a share is not fanned out.
  const std::vector<std::string> workers = AwaitWorkersLocked(lock);
  double expected_ms = 0.0;
  for (const PlanJob& job : jobs) expected_ms += ExpectedMsLocked(job);
  const int shares = SharesLocked(expected_ms, static_cast<int>(jobs.size()),
                                  static_cast<int>(workers.size()));
  std::vector<Part> parts;
  pending_.clear();  // late results of an earlier Run() count as duplicates
  for (PlanSlice& slice : SplitPlanJobsEvenly(jobs, std::max(1, shares))) {
    DispatchLocked(slice.job, std::move(slice.piece),
                   workers[static_cast<size_t>(slice.slot) % workers.size()], &parts);
  }
  return CollectLocked(lock, parts, jobs.size(), start);
}

std::vector<std::vector<Trajectory>> RemotePlanningBackend::CollectLocked(
    std::unique_lock<std::mutex>& lock, const std::vector<Part>& parts, size_t num_jobs,
    std::chrono::steady_clock::time_point start, const PlanStream::JobDone& on_done) {
  std::vector<std::vector<Trajectory>> out(num_jobs);
  // Each job's parts, in the order their trajectories concatenate.
  std::vector<std::vector<int64_t>> parts_of(num_jobs);
  for (const Part& part : parts) parts_of[part.job].push_back(part.request_id);
  std::vector<char> handed_over(num_jobs, 0);
  double handing_ms = 0.0;  // inside on_done: the caller's work, not waiting
  // Moves the trajectories of every job whose parts are all in (and planned
  // without error) into out, and hands each to on_done with the lock
  // released: results keep arriving meanwhile.
  const auto hand_over = [&] {
    for (size_t job = 0; job < num_jobs; ++job) {
      if (handed_over[job]) continue;
      const bool complete =
          std::all_of(parts_of[job].begin(), parts_of[job].end(), [&](int64_t id) {
            const Pending& p = pending_[id];
            return p.done && p.error.empty();
          });
      if (!complete) continue;
      handed_over[job] = 1;
      for (int64_t id : parts_of[job]) {
        std::vector<Trajectory>& planned = pending_[id].trajectories;
        out[job].insert(out[job].end(), std::make_move_iterator(planned.begin()),
                        std::make_move_iterator(planned.end()));
        planned.clear();
      }
      if (on_done) {
        const auto t0 = std::chrono::steady_clock::now();
        lock.unlock();
        try {
          on_done(job, out[job]);
        } catch (...) {
          lock.lock();
          throw;
        }
        lock.lock();
        handing_ms +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
      }
    }
  };
  // Wait for every part; re-assign parts whose worker has gone silent.
  std::vector<std::string> workers;
  size_t next_worker = 0;  // re-assignments go round the live workers
  auto no_worker_since = std::chrono::steady_clock::now();
  for (;;) {
    if (on_done) hand_over();
    const bool all_done = std::all_of(parts.begin(), parts.end(),
                                      [&](const Part& p) { return pending_[p.request_id].done; });
    if (all_done) break;
    cv_.wait_for(lock, std::chrono::milliseconds(5));
    workers = LiveWorkersLocked();
    if (workers.empty()) {
      if (std::chrono::steady_clock::now() - no_worker_since >
          std::chrono::milliseconds(options_.no_worker_timeout_ms)) {
        throw std::runtime_error("all planner workers fell silent with requests outstanding (" +
                                 NoWorkerReasonLocked(options_.no_worker_timeout_ms) + ")");
      }
      continue;
    }
    no_worker_since = std::chrono::steady_clock::now();
    for (const Part& part : parts) {
      Pending& p = pending_[part.request_id];
      if (p.done) continue;
      if (std::find(workers.begin(), workers.end(), p.worker_id) != workers.end()) {
        // Overdue: 4 × its expected planning plus resend_after_ms, doubled per
        // re-send. Before the session's first result no planning time is
        // known (a request queued behind others may take many times
        // resend_after_ms): then only its worker's heartbeats, not listing
        // it, tell that it was lost.
        const bool overdue =
            ms_per_trajectory_ >= 0 &&
            static_cast<double>(NowUtime() - p.sent_utime) / 1000.0 >
                (4.0 * ms_per_trajectory_ * static_cast<double>(p.trajectories_due) +
                 options_.resend_after_ms) *
                    static_cast<double>(1 << std::min(p.sends - 1, 6));
        if (p.absent_beats >= 2 || overdue) {
          // Lost on the way there or back, or the worker restarted: again.
          Send(part.request_id, p);
          ++stats_.resent;
        }
        continue;
      }
      spdlog::warn("planner worker '{}' is silent or sent a bad result; re-assigning request {} "
                   "to '{}'",
                   p.worker_id, part.request_id, workers[next_worker % workers.size()]);
      p.worker_id = workers[next_worker++ % workers.size()];
      p.sends = 0;
      Send(part.request_id, p);
      ++stats_.reassigned;
    }
  }
  // Planning on the critical path: each worker's plans of the batch run one
  // after another, so it is their total per worker, on average over the
  // workers that had any (a worker's several pieces of a streamed batch are
  // planning, not queueing). Beyond it, the longest a request spent at its
  // worker counts as queued at a busy or unbalanced worker.
  std::map<std::string, double> planned_ms;  // worker → its plans' total
  double longest_at_worker_ms = 0.0;
  for (const Part& part : parts) {
    const Pending& p = pending_[part.request_id];
    planned_ms[p.worker_id] += p.plan_ms;
    longest_at_worker_ms = std::max(longest_at_worker_ms, p.queue_ms + p.plan_ms);
  }
  double mean_planned_ms = 0.0;
  for (const auto& [worker, ms] : planned_ms) mean_planned_ms += ms;
  if (!planned_ms.empty()) mean_planned_ms /= static_cast<double>(planned_ms.size());
  const double wait_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() -
      handing_ms;
  // Durations on two clocks, and for a stream a wait that began after the
  // first requests: each part is capped so that they add up to the wait.
  const double planning = std::min(mean_planned_ms, wait_ms);
  const double queueing =
      std::clamp(longest_at_worker_ms - mean_planned_ms, 0.0, wait_ms - planning);
  stats_.wait_ms += wait_ms;
  stats_.planning_ms += planning;
  stats_.queueing_ms += queueing;
  stats_.messages_ms += wait_ms - planning - queueing;
  for (const Part& part : parts) {
    if (const Pending& p = pending_[part.request_id]; !p.error.empty()) {
      throw std::runtime_error("plan request failed: " + p.error);
    }
  }
  hand_over();  // the jobs not handed over yet, in job order
  return out;
}

// Each job is split among the workers as it comes, into single trajectories
// (PiecesLocked), each piece to the worker with the fewest trajectories of the
// stream so far: the shares end as even as Run's, the first jobs plan while
// the next are being chosen, and the last job is spread over many workers
// instead of waiting for fresh ones. A batch whose extra requests would
// exceed Options::stream_deliveries_per_plan_ms, or sent before any plan time
// was measured, is collected and run whole instead.
class RemotePlanningBackend::RemoteStream : public PlanStream {
 public:
  RemoteStream(RemotePlanningBackend& backend, int expected_jobs)
      : b_(backend), expected_jobs_(std::max(1, expected_jobs)) {}

  void Add(PlanJob job) override {
    std::unique_lock<std::mutex> lock(b_.mutex_);
    if (workers_.empty() && !collecting_) {
      workers_ = b_.AwaitWorkersLocked(lock);
      // The batch taken as expected_jobs_ jobs like this one: the requests
      // streaming it sends beyond the fewest that sending it whole would
      // (Run: a request per job or per share, whichever are more), times the
      // workers that hear each (those sharing its URL). Where streaming sends
      // no more requests, as for plans too short to split, it costs nothing
      // a whole batch would not.
      const int w = static_cast<int>(workers_.size());
      const int64_t streamed = expected_jobs_ * b_.PiecesLocked(job, w);
      const int64_t whole = std::max<int64_t>(
          expected_jobs_,
          b_.SharesLocked(static_cast<double>(expected_jobs_) * b_.ExpectedMsLocked(job),
                          static_cast<int>(expected_jobs_), w));
      const double extra_deliveries =
          static_cast<double>(std::max<int64_t>(0, streamed - whole) * b_.HearersLocked(workers_));
      if (b_.ms_per_trajectory_ < 0 ||
          extra_deliveries > b_.options_.stream_deliveries_per_plan_ms * b_.ms_per_trajectory_) {
        collecting_ = true;  // planned together in Finish, as by Run
        workers_.clear();
      } else {
        load_.assign(workers_.size(), 0);
        b_.pending_.clear();  // late results of an earlier Run() count as duplicates
      }
    }
    if (collecting_) {
      collected_.push_back(std::move(job));
      return;
    }
    const int pieces = b_.PiecesLocked(job, static_cast<int>(workers_.size()));
    const size_t index = jobs_++;
    for (PlanJob& piece : SplitPlanJob(job, pieces)) {
      // Pieces come largest first; each goes to the least loaded worker.
      const size_t least = static_cast<size_t>(
          std::min_element(load_.begin(), load_.end()) - load_.begin());
      load_[least] += PlanJobSize(piece);
      b_.DispatchLocked(index, std::move(piece), workers_[least], &parts_);
    }
  }

  std::vector<std::vector<Trajectory>> Finish(const JobDone& on_done) override {
    if (collecting_) return RunAndHandOver(b_, collected_, on_done);
    const auto start = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(b_.mutex_);
    return b_.CollectLocked(lock, parts_, jobs_, start, on_done);
  }

 private:
  RemotePlanningBackend& b_;
  std::vector<std::string> workers_;  // live when the first job came
  std::vector<int> load_;             // trajectories sent to each of workers_
  std::vector<Part> parts_;
  size_t jobs_ = 0;
  int64_t expected_jobs_;
  // Past the delivery budget: the jobs wait for Finish and go out together.
  bool collecting_ = false;
  std::vector<PlanJob> collected_;
};

std::unique_ptr<PlanStream> RemotePlanningBackend::Stream(int expected_jobs) {
  return std::make_unique<RemoteStream>(*this, expected_jobs);
}

}  // namespace cred
