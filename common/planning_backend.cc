#include "common/planning_backend.h"

#include <algorithm>
#include <exception>
#include <future>

#include "common/check.h"

namespace cred {

PlanJob SlicePlanJob(const PlanJob& job, int begin, int size) {
  const int total = PlanJobSize(job);
  CRED_CHECK_ARG(begin >= 0 && size >= 0 && begin + size <= total,
                 "slice [" << begin << ", " << begin + size << ") of a job of " << total);
  PlanJob part = job;
  if (job.kind == PlanJob::Kind::kRandomRollouts) {
    part.count = size;
  } else {
    part.weights = job.weights.middleRows(begin, size);
  }
  part.seed = job.seed + kRolloutSeedStride * static_cast<uint64_t>(begin);
  return part;
}

std::vector<PlanJob> SplitPlanJob(const PlanJob& job, int parts) {
  CRED_CHECK_ARG(parts >= 1, "parts must be >= 1, got " << parts);
  const int total = PlanJobSize(job);
  parts = std::max(1, std::min(parts, total));
  std::vector<PlanJob> out;
  int begin = 0;
  for (int p = 0; p < parts; ++p) {
    const int size = total / parts + (p < total % parts ? 1 : 0);
    out.push_back(SlicePlanJob(job, begin, size));
    begin += size;
  }
  return out;
}

std::vector<PlanSlice> SplitPlanJobsEvenly(const std::vector<PlanJob>& jobs, int slots) {
  CRED_CHECK_ARG(slots >= 1, "slots must be >= 1, got " << slots);
  long total = 0;
  for (const PlanJob& job : jobs) total += PlanJobSize(job);
  std::vector<PlanSlice> out;
  int slot = 0;
  long quota = total / slots + (0 < total % slots ? 1 : 0);  // of the current slot
  for (size_t j = 0; j < jobs.size(); ++j) {
    const int size = PlanJobSize(jobs[j]);
    if (size == 0) {  // nothing to plan, but the job still needs its (empty) answer
      out.push_back({j, jobs[j], slot});
      continue;
    }
    for (int begin = 0; begin < size;) {
      const int take = static_cast<int>(std::min<long>(size - begin, quota));
      out.push_back({j, SlicePlanJob(jobs[j], begin, take), slot});
      begin += take;
      quota -= take;
      if (quota == 0 && slot + 1 < slots) {
        ++slot;
        quota = total / slots + (slot < total % slots ? 1 : 0);
      }
    }
  }
  return out;
}

std::vector<std::vector<Trajectory>> RunAndHandOver(PlanningBackend& backend,
                                                    const std::vector<PlanJob>& jobs,
                                                    const PlanStream::JobDone& on_done) {
  std::vector<std::vector<Trajectory>> out = backend.Run(jobs);
  if (on_done) {
    for (size_t j = 0; j < out.size(); ++j) on_done(j, out[j]);
  }
  return out;
}

namespace {
class CollectingStream : public PlanStream {
 public:
  explicit CollectingStream(PlanningBackend& backend) : backend_(backend) {}
  void Add(PlanJob job) override { jobs_.push_back(std::move(job)); }
  std::vector<std::vector<Trajectory>> Finish(const JobDone& on_done) override {
    return RunAndHandOver(backend_, jobs_, on_done);
  }

 private:
  PlanningBackend& backend_;
  std::vector<PlanJob> jobs_;
};
}  // namespace

std::unique_ptr<PlanStream> PlanningBackend::Stream(int /*expected_jobs*/) {
  return std::make_unique<CollectingStream>(*this);
}

LocalPlanningBackend::LocalPlanningBackend(const Domain& domain, Options options)
    : domain_(domain) {
  int n = options.num_threads;
  if (n <= 0) n = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  CRED_CHECK_ARG(n <= 256, "num_threads must be <= 256, got " << n);
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

LocalPlanningBackend::~LocalPlanningBackend() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
}

void LocalPlanningBackend::WorkerLoop() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;
      task = std::move(tasks_.front());
      tasks_.pop();
    }
    task();
  }
}

std::vector<std::vector<Trajectory>> LocalPlanningBackend::Run(const std::vector<PlanJob>& jobs) {
  // Split every job so that all threads have work, then reassemble in order.
  struct Part {
    size_t job;
    std::future<std::vector<Trajectory>> result;
  };
  std::vector<Part> parts;
  const int per_job = std::max(1, num_threads() / std::max<int>(1, jobs.size()));
  for (size_t j = 0; j < jobs.size(); ++j) {
    ValidatePlanJob(domain_, jobs[j]);
    for (PlanJob& piece : SplitPlanJob(jobs[j], per_job)) {
      auto task = std::make_shared<std::packaged_task<std::vector<Trajectory>()>>(
          [this, piece = std::move(piece)] { return ExecutePlanJob(domain_, piece); });
      parts.push_back({j, task->get_future()});
      {
        std::lock_guard<std::mutex> lock(mutex_);
        tasks_.push([task] { (*task)(); });
      }
      cv_.notify_one();
    }
  }
  std::vector<std::vector<Trajectory>> out(jobs.size());
  std::exception_ptr first_error;
  for (Part& part : parts) {
    try {
      auto trajectories = part.result.get();
      auto& dest = out[part.job];
      dest.insert(dest.end(), std::make_move_iterator(trajectories.begin()),
                  std::make_move_iterator(trajectories.end()));
    } catch (...) {
      if (!first_error) first_error = std::current_exception();
    }
  }
  if (first_error) std::rethrow_exception(first_error);
  return out;
}

}  // namespace cred
