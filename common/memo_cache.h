#pragma once
// A bounded, thread-safe memo of a deterministic computation: what a domain
// uses to plan a (θ, w) once when a method asks for many rollouts of it
// (MBP's hundreds of ε-greedy rollouts of one mean-belief w per round).
// Because the computation is deterministic, callers see the same values with
// or without the memo; it only saves time.

#include <cstddef>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

namespace cred {

template <class Value>
class MemoCache {
 public:
  using Key = std::vector<double>;

  // Holds at most `capacity` values; when full it starts afresh (the callers'
  // keys come in bursts: one round's few (θ, w)).
  explicit MemoCache(size_t capacity = 1024) : capacity_(capacity) {}

  // The value of key: kept, or compute() (called outside the lock, so
  // concurrent callers of one new key may both compute it, with one result).
  template <class Compute>
  Value GetOrCompute(const Key& key, Compute&& compute) const {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      const auto it = values_.find(key);
      if (it != values_.end()) return it->second;
    }
    Value value = compute();
    const std::lock_guard<std::mutex> lock(mutex_);
    if (values_.size() >= capacity_) values_.clear();
    values_.emplace(key, value);
    return value;
  }

  size_t size() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return values_.size();
  }

 private:
  const size_t capacity_;
  mutable std::mutex mutex_;
  mutable std::map<Key, Value> values_;
};

}  // namespace cred
