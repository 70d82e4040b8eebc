#pragma once
// One thread that runs posted tasks in order: services hand their heavy work
// (sampling, planning, query generation) to it so the transport's dispatch
// thread is never blocked.

#include <condition_variable>
#include <functional>
#include <mutex>
#include <queue>
#include <string>
#include <thread>

namespace cred {

class WorkQueue {
 public:
  // name: used in the log line of a task that throws.
  explicit WorkQueue(std::string name);
  // Finishes the task under way, drops the rest, joins the thread.
  ~WorkQueue();
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  // Tasks run one at a time in posting order. An exception escaping a task
  // is logged and the queue goes on.
  void Post(std::function<void()> task);
  // Tasks posted but not finished.
  size_t pending() const;

 private:
  void Loop();

  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::queue<std::function<void()>> tasks_;
  size_t running_ = 0;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace cred
