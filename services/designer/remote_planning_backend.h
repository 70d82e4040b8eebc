#pragma once
// The designer's PlanningBackend over LCM: splits plan jobs across the
// planner workers that are alive (heard from within worker_timeout_ms),
// addresses each PLAN_REQUEST to one worker by id, re-assigns a request whose
// worker has fallen silent, and drops duplicate or late PLAN_RESULTs by
// request id.
//
// Loss and restarts (docs/protocol.md): a request whose result has not come
// within resend_after (a few times the planning expected before it, its
// own and its worker's queue, plus a round trip, doubling with each re-send) is sent again; so is one that two
// heartbeats of its worker, heard after it was sent, do not list (lost on the
// way there or back). The worker ignores a re-send of what it is planning and
// repeats a result it still has, so re-sending early costs a message. A
// worker whose heartbeat carries a new process instance has restarted: its
// outstanding requests are sent again. Workers of another domain or another
// domain fingerprint (another map, model or config) get no work and are named
// when no worker can take it.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/planning_backend.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/transport.h"
#include "services/wire/transport_pool.h"

namespace cred {

class RemotePlanningBackend : public PlanningBackend {
 public:
  struct Options {
    std::string domain;  // only workers announcing this domain get work
    // Only workers announcing this DomainFingerprint get work; "" takes any.
    std::string fingerprint;
    // A udpm:// URL to hear PLAN_RESULTs on, named in every request as its
    // reply URL (docs/pipeline.md, "Plan traffic"); results on the session
    // transport are heard too. "": the session transport only. Requests go
    // to each worker's announced plan_url (its heartbeat), or the session's.
    std::string plan_url;
    // A worker whose last heartbeat is older than this is considered gone
    // and its outstanding requests go to another worker.
    int worker_timeout_ms = 1000;
    // How long Run() waits for the first worker to appear, and how long it
    // waits in all for a job without any live worker, before failing.
    int no_worker_timeout_ms = 10000;
    // A job is split across workers only into parts expected to plan for at
    // least this long (from the workers' measured time per trajectory), so
    // work smaller than a message round trip is not fanned out. 0: always
    // split across every live worker.
    double min_part_ms = 2.0;
    // A streamed batch (Stream) goes out job by job, each in single-
    // trajectory pieces to as many workers (fewer where a piece would be
    // expected below min_part_ms), only while the requests it sends beyond
    // those of the batch sent whole, times the workers that hear each of
    // them, stay within this many per millisecond of the workers' measured
    // time per trajectory; otherwise it is run whole, as by Run. udpm
    // delivers every request to every process on its group and port:
    // workers sharing one hear each other's requests, and on a few cores
    // that work, moved onto the designer's critical path, costs more than
    // the overlap gains unless the plans are long (docs/scaling.md). Plans
    // too short to split send no more requests streamed than whole, so once
    // a plan time is measured they always stream.
    double stream_deliveries_per_plan_ms = 80.0;
    // A result not heard this long after its request, beyond 4 × the
    // planning expected before it (its own and that of the requests ahead of
    // it at its worker), makes the request go out again. Until a first
    // result gives the planning time, only heartbeats find lost requests.
    int resend_after_ms = 15;
    // With no usable worker, warn after this long (and as often), naming
    // the workers heard that cannot take the work.
    int report_after_ms = 3000;
    std::string sender = kDesignerSender;
  };

  RemotePlanningBackend(Transport& transport, Options options);
  ~RemotePlanningBackend() override;

  // Headers of the requests carry this session and round.
  void BeginRound(const std::string& session_id, int round) override;

  std::vector<std::vector<Trajectory>> Run(const std::vector<PlanJob>& jobs) override;
  // Sends each job on as soon as it is added (a kriging-believer batch: the
  // workers plan the first environments while the designer chooses the next).
  std::unique_ptr<PlanStream> Stream(int expected_jobs) override;

  // Workers heard from within worker_timeout_ms, sorted by id.
  std::vector<std::string> LiveWorkers() const;
  // Workers heard that cannot get this session's work, each with why.
  std::vector<std::string> MismatchedWorkers() const;
  // Blocks until at least `count` workers are live or timeout_ms passes.
  bool WaitForWorkers(int count, int timeout_ms) const;

  struct Stats {
    int64_t requests_sent = 0;
    int64_t reassigned = 0;          // requests re-sent to another worker
    int64_t resent = 0;              // requests re-sent after loss or a worker's restart
    int64_t duplicates_dropped = 0;  // results for requests already done
    int64_t results_received = 0;
    // Time inside Run() (for a stream: inside Finish(), while the designer
    // waits), split as wait = planning + queueing + messages, each capped so
    // that they add up to the wait: planning is the workers' planning on the
    // critical path (per batch, the total plan_ms of each worker's requests,
    // on average over the workers that had any: they plan in parallel, each
    // its requests one after another); queueing is the longest time a request
    // spent at its worker (queue_ms + plan_ms) beyond that, i.e. requests
    // queued behind others at a busy worker of an unbalanced split; messages
    // is the rest, the time no worker held the slowest request: messages in
    // flight, dispatch, re-sends and re-assignment.
    double wait_ms = 0.0;
    double planning_ms = 0.0;
    double queueing_ms = 0.0;
    double messages_ms = 0.0;
  };
  Stats stats() const;

 private:
  struct Pending {
    PlanJob job;
    std::string worker_id;
    int64_t sent_utime = 0;
    int sends = 0;          // times sent to its current worker
    // Its trajectories and those of the requests ahead of it at its worker:
    // times the workers' average time per trajectory, when it is due.
    int64_t trajectories_due = 0;
    int absent_beats = 0;  // heartbeats of its worker, heard after sending, not listing it
    bool done = false;
    double plan_ms = 0.0;  // the worker's own planning time
    double queue_ms = 0.0;  // how long it waited at the worker before planning began
    std::string error;
    std::vector<Trajectory> trajectories;
  };
  struct Part {
    size_t job;
    int64_t request_id;
  };
  class RemoteStream;
  void OnHeartbeat(const heartbeat_t& beat);
  void OnResult(const plan_result_t& result);
  // Requires mutex_.
  std::vector<std::string> LiveWorkersLocked() const;
  std::string NoWorkerReasonLocked(int waited_ms) const;
  void Send(int64_t request_id, Pending& pending);
  // The most of `workers` that share one plan URL: how many hear a request.
  int HearersLocked(const std::vector<std::string>& workers) const;
  // The live workers, once there is one (waiting and warning as Run does).
  std::vector<std::string> AwaitWorkersLocked(std::unique_lock<std::mutex>& lock);
  // From the workers' average time per trajectory; < 0 before any result.
  double ExpectedMsLocked(const PlanJob& job) const;
  // The shares Run splits `jobs` jobs of expected_ms in all into among
  // `workers`: one per worker, but none expected below min_part_ms (and no
  // fewer than the jobs, up to the workers).
  int SharesLocked(double expected_ms, int jobs, int workers) const;
  // The pieces a stream splits `job` into among `workers`: one per
  // trajectory up to the workers, but none expected below min_part_ms.
  int PiecesLocked(const PlanJob& job, int workers) const;
  // Sends `piece` of jobs[job] to `worker` and records it in *parts.
  void DispatchLocked(size_t job, PlanJob piece, const std::string& worker,
                      std::vector<Part>* parts);
  // Waits for every part (re-sending and re-assigning), adds to the stats
  // the wait since `start`, and returns the trajectories of each job. With
  // on_done set, hands over each job as soon as its parts are in, with the
  // lock released (PlanStream::Finish).
  std::vector<std::vector<Trajectory>> CollectLocked(std::unique_lock<std::mutex>& lock,
                                                     const std::vector<Part>& parts,
                                                     size_t num_jobs,
                                                     std::chrono::steady_clock::time_point start,
                                                     const PlanStream::JobDone& on_done = {});

  Transport& transport_;
  Options options_;
  HeaderStamper stamper_;
  TransportPool transports_;  // the session's, plan_url's and the workers' plan URLs'
  Transport* results_ = nullptr;  // plan_url's transport (the session's when "")
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::map<std::string, int64_t> last_heard_utime_;  // worker id → heartbeat time
  std::map<std::string, int64_t> instance_;          // worker id → its process instance
  std::map<std::string, std::string> mismatched_;    // worker id → why it gets no work
  std::map<std::string, std::string> plan_url_;      // worker id → where its requests go
  // worker id → (plan URL, why): URLs that could not be opened, until it announces another.
  std::map<std::string, std::pair<std::string, std::string>> unreachable_;
  std::map<int64_t, Pending> pending_;               // request id → request
  int64_t next_request_id_;  // starts at a random value: ids differ across designer restarts
  std::string session_id_;
  int round_ = 0;
  double ms_per_trajectory_ = -1.0;  // moving average over results; < 0: none yet
  Stats stats_;
  MessageValidator validator_;  // sizes and finite values of results
  SubscriptionId heartbeat_sub_ = 0;
  SubscriptionId result_sub_ = 0;
  SubscriptionId plan_result_sub_ = 0;
};

}  // namespace cred
