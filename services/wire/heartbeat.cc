#include "services/wire/heartbeat.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "common/check.h"
#include "services/wire/channels.h"

namespace cred {

Heartbeater::Heartbeater(Transport& transport, Options options, Fill fill)
    : transport_(transport),
      options_(std::move(options)),
      fill_(std::move(fill)),
      stamper_(options_.sender) {
  CRED_CHECK_ARG(!options_.role.empty(), "a heartbeat needs a role");
  CRED_CHECK_ARG(options_.period_ms >= 10,
                 "heartbeat period must be >= 10 ms, got " << options_.period_ms);
  thread_ = std::thread([this] { Loop(); });
}

Heartbeater::~Heartbeater() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
  Beat(heartbeat_t::STATE_STOPPING);
}

void Heartbeater::Beat(int8_t state_override) {
  heartbeat_t beat{};
  beat.header = stamper_.Make("", 0);
  beat.role = options_.role;
  beat.worker_id = options_.worker_id;
  beat.domain = options_.domain;
  beat.fingerprint = options_.fingerprint;
  beat.plan_url = options_.plan_url;
  beat.state = heartbeat_t::STATE_IDLE;
  try {
    if (fill_) fill_(beat);
    if (state_override >= 0) beat.state = state_override;
    beat.num_pending = MessageCount(beat.pending.size(), "pending requests");
    transport_.Publish(channels::kHeartbeat, beat);
  } catch (const std::exception& e) {
    spdlog::warn("{}: heartbeat failed: {}", options_.sender, e.what());
  }
}

void Heartbeater::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    lock.unlock();
    Beat(-1);
    lock.lock();
    cv_.wait_for(lock, std::chrono::milliseconds(options_.period_ms), [this] { return stopping_; });
  }
}

}  // namespace cred
