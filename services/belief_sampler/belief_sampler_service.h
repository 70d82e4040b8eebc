#pragma once
// Belief sampler service: owns the posterior over w. On SESSION_START it
// publishes the prior belief for round 1; on the PREFERENCE of round k (for
// the QUERY of round k it has seen) it re-samples given all k answers and
// publishes the BELIEF for round k + 1.

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/belief.h"
#include "common/likelihood.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/subscriptions.h"
#include "services/wire/transport.h"
#include "services/wire/work_queue.h"

namespace cred {

class BeliefSamplerService {
 public:
  struct Options {
    std::string sender = "belief-sampler";
    // Only this session is served; empty: the first SESSION_START heard.
    std::string session_filter;
  };

  BeliefSamplerService(Transport& transport, Options options);
  ~BeliefSamplerService();
  BeliefSamplerService(const BeliefSamplerService&) = delete;
  BeliefSamplerService& operator=(const BeliefSamplerService&) = delete;

  int64_t rejected() const;

 private:
  void OnSessionStart(const session_start_t& start);
  void OnQuery(const query_t& query);
  void OnPreference(const preference_t& preference);
  void Reject(const char* channel, const header_t& header, const std::string& reason);
  // On the work queue: samples given answers_[0..n) and publishes.
  void SampleAndPublish(size_t num_answers);

  Transport& transport_;
  Options options_;
  HeaderStamper stamper_;
  std::unique_ptr<WorkQueue> queue_;
  mutable std::mutex mutex_;
  std::string session_id_;
  int dim_ = 0;
  BeliefSampler::Options sampler_options_;
  uint64_t seed_ = 0;
  std::map<int, query_t> queries_;      // round → its query (features)
  std::vector<Preference> answers_;     // answers_[k] answers round k + 1
  size_t published_for_ = SIZE_MAX;     // num_answers of the last belief published
  int64_t rejected_ = 0;
  MessageValidator validator_;  // sizes, dimensions, finite values
  Subscriptions subscriptions_;  // last: unsubscribed first
};

}  // namespace cred
