#include "common/parallel_for.h"

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>

namespace cred {
namespace internal {
namespace {

// One call's tasks, claimed one at a time by whoever runs them.
struct Job {
  Job(int tasks, const std::function<void(int)>* task) : tasks(tasks), task(task) {}
  const int tasks;
  // Valid until every task has run; a pool thread that wakes later claims
  // nothing and never touches it.
  const std::function<void(int)>* task;
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::mutex mutex;
  std::condition_variable finished;
};

// Runs unclaimed tasks until none is left.
void Drain(Job& job) {
  for (int t = job.next.fetch_add(1); t < job.tasks; t = job.next.fetch_add(1)) {
    (*job.task)(t);
    if (job.done.fetch_add(1) + 1 == job.tasks) {
      std::lock_guard<std::mutex> lock(job.mutex);
      job.finished.notify_all();
    }
  }
}

class Pool {
 public:
  // Never destroyed: its threads wait until the process exits.
  static Pool& Instance() {
    static Pool* pool = new Pool();
    return *pool;
  }

  void Run(int tasks, const std::function<void(int)>& task) {
    auto job = std::make_shared<Job>(tasks, &task);
    const int here = sched_getcpu();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      int offered = 0;
      for (auto& helper : helpers_) {
        if (offered + 1 >= tasks) break;
        if (helper->job != nullptr || (helper->cpu >= 0 && helper->cpu == here)) continue;
        helper->job = job;
        helper->wake.notify_one();
        ++offered;
      }
    }
    Drain(*job);
    std::unique_lock<std::mutex> lock(job->mutex);
    job->finished.wait(lock, [&] { return job->done.load() == job->tasks; });
  }

  std::vector<int> cpus() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<int> out;
    for (const auto& helper : helpers_) out.push_back(helper->cpu);
    return out;
  }

 private:
  struct Helper {
    int cpu = -1;  // the CPU it is bound to; -1 when binding failed
    std::condition_variable wake;
    std::shared_ptr<Job> job;  // guarded by Pool::mutex_; set while it has work
  };

  Pool() {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    std::vector<int> cpus;
    if (sched_getaffinity(0, sizeof allowed, &allowed) == 0) {
      for (int c = 0; c < CPU_SETSIZE; ++c) {
        if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
      }
    }
    if (cpus.empty()) cpus.assign(static_cast<size_t>(ResolveThreads(0)), -1);
    for (int cpu : cpus) {
      auto helper = std::make_unique<Helper>();
      helper->cpu = cpu;
      Helper* h = helper.get();
      std::thread thread([this, h] { Loop(h); });
      if (cpu >= 0) {
        cpu_set_t one;
        CPU_ZERO(&one);
        CPU_SET(cpu, &one);
        if (pthread_setaffinity_np(thread.native_handle(), sizeof one, &one) != 0) {
          std::lock_guard<std::mutex> lock(mutex_);
          h->cpu = -1;  // runs wherever the kernel puts it
        }
      }
      thread.detach();
      helpers_.push_back(std::move(helper));
    }
  }

  void Loop(Helper* h) {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      h->wake.wait(lock, [&] { return h->job != nullptr; });
      const std::shared_ptr<Job> job = h->job;
      lock.unlock();
      Drain(*job);
      lock.lock();
      h->job.reset();
    }
  }

  std::mutex mutex_;
  std::vector<std::unique_ptr<Helper>> helpers_;  // fixed after construction
};

}  // namespace

void RunOnPool(int tasks, const std::function<void(int)>& task) {
  if (tasks <= 0) return;
  Pool::Instance().Run(tasks, task);
}

std::vector<int> PoolCpus() { return Pool::Instance().cpus(); }

}  // namespace internal
}  // namespace cred
