#pragma once
// Where plan jobs run. The query generator only sees this interface: the
// in-process backend runs jobs on local threads; the pipeline's designer
// implements it by sending PLAN_REQUESTs to planner workers.

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <queue>
#include <string>
#include <thread>
#include <vector>

#include "common/plan_job.h"

namespace cred {

// A batch whose jobs become known one at a time, as the points of a
// kriging-believer batch do (each is chosen only after the one before), so
// a backend can plan the first while the next is being chosen. Result i
// belongs to the i-th job added.
class PlanStream {
 public:
  // Job i's trajectories, complete: lets the caller use the first jobs of a
  // batch while its later ones are still planned.
  using JobDone = std::function<void(size_t job, const std::vector<Trajectory>& trajectories)>;

  virtual ~PlanStream() = default;
  virtual void Add(PlanJob job) = 0;
  // Waits for every job added; throws as PlanningBackend::Run does. Calls
  // on_done (when set) on this thread once for each job that planned
  // without error, as soon as its trajectories are all in (in any order),
  // before returning them all.
  virtual std::vector<std::vector<Trajectory>> Finish(const JobDone& on_done) = 0;
  std::vector<std::vector<Trajectory>> Finish() { return Finish(JobDone()); }
};

class PlanningBackend {
 public:
  virtual ~PlanningBackend() = default;
  // Runs every job (possibly concurrently); result i belongs to job i.
  // Throws when a job cannot be completed.
  virtual std::vector<std::vector<Trajectory>> Run(const std::vector<PlanJob>& jobs) = 0;
  // A stream of about `expected_jobs` jobs giving the same results as Run
  // on them. By default the jobs are collected and Finish runs them together.
  virtual std::unique_ptr<PlanStream> Stream(int expected_jobs);
  // The session and round the following jobs belong to (remote backends put
  // them on the wire; local ones need not care).
  virtual void BeginRound(const std::string& /*session_id*/, int /*round*/) {}
};

// Splits a job's weights (or rollout count) into at most `parts` jobs of
// near-equal size, in order, so results concatenate back to the original
// job's: rollout i keeps its seed, so results do not depend on the split.
std::vector<PlanJob> SplitPlanJob(const PlanJob& job, int parts);

// Rows [begin, begin + size) of a job's weights (or that many of its
// rollouts, from rollout `begin`), seeded so that its trajectories equal
// those of the whole job at the same indices.
PlanJob SlicePlanJob(const PlanJob& job, int begin, int size);

// One piece of a batch split over `slots` planners: a slice of jobs[job].
struct PlanSlice {
  size_t job = 0;
  PlanJob piece;
  int slot = 0;
};

// Splits the trajectories of all jobs into `slots` shares whose sizes differ
// by at most one, so that the batch takes as long as ceil(total / slots)
// plans rather than whatever whole jobs add up to at the busiest planner.
// Shares are filled in job order; a job that straddles two shares is sliced,
// so slices come out in job order and, within a job, in row order.
std::vector<PlanSlice> SplitPlanJobsEvenly(const std::vector<PlanJob>& jobs, int slots);

// A stream's Finish for a batch planned whole: backend.Run(jobs), then
// on_done (when set) for each job in order.
std::vector<std::vector<Trajectory>> RunAndHandOver(PlanningBackend& backend,
                                                    const std::vector<PlanJob>& jobs,
                                                    const PlanStream::JobDone& on_done);

// Runs jobs on a fixed pool of threads in this process.
class LocalPlanningBackend : public PlanningBackend {
 public:
  struct Options {
    int num_threads = 0;  // 0: std::thread::hardware_concurrency()
  };
  LocalPlanningBackend(const Domain& domain, Options options);
  explicit LocalPlanningBackend(const Domain& domain) : LocalPlanningBackend(domain, Options()) {}
  ~LocalPlanningBackend() override;
  LocalPlanningBackend(const LocalPlanningBackend&) = delete;
  LocalPlanningBackend& operator=(const LocalPlanningBackend&) = delete;

  std::vector<std::vector<Trajectory>> Run(const std::vector<PlanJob>& jobs) override;
  int num_threads() const { return static_cast<int>(threads_.size()); }

 private:
  void WorkerLoop();

  const Domain& domain_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::queue<std::function<void()>> tasks_;
  bool stopping_ = false;
};

}  // namespace cred
