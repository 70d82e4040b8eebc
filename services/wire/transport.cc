#include "services/wire/transport.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <utility>

namespace cred {

namespace {
// True on a thread that is running a handler; HandleOnce must not recurse.
thread_local bool t_in_handler = false;
}  // namespace

// ------------------------------------------------------------------ Transport

void Transport::CheckChannel(const std::string& channel) {
  CRED_CHECK_ARG(!channel.empty(), "empty channel name");
  CRED_CHECK_ARG(channel.size() <= kMaxChannelLength,
                 "channel name '" << channel << "' is longer than " << kMaxChannelLength
                                  << " characters");
}

void Transport::Publish(const std::string& channel, const void* data, size_t size) {
  CheckChannel(channel);
  CRED_CHECK_ARG(data != nullptr || size == 0, "null data for " << size << " bytes on " << channel);
  CRED_CHECK_ARG(size <= static_cast<size_t>(LCM_MAX_MESSAGE_SIZE),
                 size << " bytes on " << channel << " exceed LCM's limit of "
                      << LCM_MAX_MESSAGE_SIZE);
  DoPublish(channel, data, size);
}

SubscriptionId Transport::Subscribe(const std::string& channel, RawHandler handler,
                                    int queue_capacity) {
  CheckChannel(channel);
  CRED_CHECK_ARG(static_cast<bool>(handler), "empty handler for " << channel);
  CRED_CHECK_ARG(queue_capacity >= 1,
                 "queue capacity for " << channel << " must be >= 1, got " << queue_capacity);
  return DoSubscribe(channel, std::move(handler), queue_capacity);
}

void Transport::SetErrorHandler(ErrorHandler handler) {
  std::lock_guard<std::mutex> lock(error_mutex_);
  error_handler_ = std::move(handler);
}

void Transport::ReportError(const std::string& channel, const std::string& reason) {
  errors_reported_.fetch_add(1);
  ErrorHandler handler;
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    handler = error_handler_;
  }
  if (!handler) {
    spdlog::warn("dropped message on {}: {}", channel, reason);
    return;
  }
  try {
    handler(channel, reason);
  } catch (const std::exception& e) {
    spdlog::error("error handler threw for {} ({}): {}", channel, reason, e.what());
  } catch (...) {
    spdlog::error("error handler threw for {} ({})", channel, reason);
  }
}

// --------------------------------------------------------------- LcmTransport

struct LcmTransport::Entry {
  LcmTransport* owner = nullptr;
  std::string channel;
  RawHandler handler;
  int queue_capacity = 0;
  lcm_subscription_t* lcm_subscription = nullptr;
  // Held while the handler runs, so Unsubscribe on another thread waits for a
  // running call; recursive so a handler may unsubscribe itself.
  std::recursive_mutex call_mutex;
  bool active = true;  // guarded by call_mutex

  static void Dispatch(const lcm_recv_buf_t* buffer, const char* channel, void* user_data) {
    auto* entry = static_cast<Entry*>(user_data);
    std::lock_guard<std::recursive_mutex> lock(entry->call_mutex);
    if (!entry->active) return;
    size_t size = buffer->data_size;
    if (entry->owner->authenticator_) {
      const std::optional<size_t> body = entry->owner->Authenticate(channel, buffer);
      if (!body) return;
      size = *body;
    }
    const RawView raw{channel, static_cast<const uint8_t*>(buffer->data), size,
                      buffer->recv_utime};
    t_in_handler = true;
    try {
      entry->handler(raw);
    } catch (const std::exception& e) {
      entry->owner->ReportError(channel, std::string("handler threw: ") + e.what());
    } catch (...) {
      entry->owner->ReportError(channel, "handler threw a non-standard exception");
    }
    t_in_handler = false;
  }
};

LcmTransport::LcmTransport(const std::string& url) : LcmTransport([&] {
  Options options;
  options.url = url;
  return options;
}()) {}

LcmTransport::LcmTransport(Options options) : options_(std::move(options)) {
  CRED_CHECK_ARG(!options_.url.empty(),
                 "empty LCM URL (use memq:// in one process or udpm://... across processes)");
  CRED_CHECK_ARG(options_.dispatch_poll_ms >= 1,
                 "dispatch_poll_ms must be >= 1, got " << options_.dispatch_poll_ms);
  if (options_.key) authenticator_ = std::make_unique<MessageAuthenticator>(*options_.key);
  lcm_ = std::make_unique<lcm::LCM>(options_.url);
  if (!lcm_->good()) {
    lcm_.reset();
    throw TransportError("cannot open LCM URL '" + options_.url +
                         "': unknown provider, malformed URL, or (udpm) no multicast route; "
                         "LCM's own message is on stderr");
  }
}

std::unique_ptr<Transport> LcmTransport::OpenSibling(const std::string& url) const {
  Options options = options_;
  options.url = url;
  return std::make_unique<LcmTransport>(std::move(options));
}

LcmTransport::~LcmTransport() {
  Stop();
  // lcm_destroy frees LCM's subscriptions; only then may the entries go.
  lcm_.reset();
  subscriptions_.clear();
  retired_.clear();
}

std::optional<size_t> LcmTransport::Authenticate(const char* channel,
                                                 const lcm_recv_buf_t* buffer) {
  const auto* data = static_cast<const uint8_t*>(buffer->data);
  const size_t size = buffer->data_size;
  std::array<uint8_t, 32> mac{};
  if (size >= 32) std::memcpy(mac.data(), data + size - 32, 32);
  if (verdict_.data == buffer->data && verdict_.recv_utime == buffer->recv_utime &&
      verdict_.mac == mac) {
    return verdict_.body;  // the same message, dispatched to another subscription
  }
  std::string reason;
  verdict_ = {buffer->data, buffer->recv_utime, mac,
              authenticator_->Open(channel, data, size, &reason)};
  if (!verdict_.body) {
    ++rejections_unlogged_;
    const int64_t now = NowUtime();
    if (now - last_rejection_log_utime_ >= 1000000) {
      spdlog::warn("dropped {} message(s) that failed authentication; the last on {}: {}",
                   rejections_unlogged_, channel, reason);
      last_rejection_log_utime_ = now;
      rejections_unlogged_ = 0;
    }
  }
  return verdict_.body;
}

MessageAuthenticator::Stats LcmTransport::authentication_stats() const {
  return authenticator_ ? authenticator_->stats() : MessageAuthenticator::Stats{};
}

void LcmTransport::DoPublish(const std::string& channel, const void* data, size_t size) {
  int status;
  {
    std::lock_guard<std::mutex> lock(publish_mutex_);
    if (authenticator_) {
      const std::vector<uint8_t> sealed =
          authenticator_->Seal(channel, static_cast<const uint8_t*>(data), size);
      status = lcm_->publish(channel, sealed.data(), static_cast<unsigned int>(sealed.size()));
    } else {
      status = lcm_->publish(channel, data, static_cast<unsigned int>(size));
    }
  }
  if (status != 0) {
    throw TransportError("publishing " + std::to_string(size) + " bytes on " + channel + " via " +
                         options_.url + " failed (status " + std::to_string(status) + ")");
  }
}

SubscriptionId LcmTransport::DoSubscribe(const std::string& channel, RawHandler handler,
                                         int queue_capacity) {
  auto entry = std::make_shared<Entry>();
  entry->owner = this;
  entry->channel = channel;
  entry->handler = std::move(handler);
  entry->queue_capacity = queue_capacity;

  std::lock_guard<std::mutex> lock(subscriptions_mutex_);
  entry->lcm_subscription =
      lcm_subscribe(lcm_->getUnderlyingLCM(), channel.c_str(), &Entry::Dispatch, entry.get());
  CRED_CHECK_ARG(entry->lcm_subscription != nullptr,
                 "LCM refused the subscription to '" << channel
                                                     << "' (not a valid regular expression?)");
  if (lcm_subscription_set_queue_capacity(entry->lcm_subscription, queue_capacity) != 0) {
    lcm_unsubscribe(lcm_->getUnderlyingLCM(), entry->lcm_subscription);
    throw TransportError("LCM could not set queue capacity " + std::to_string(queue_capacity) +
                         " on " + channel);
  }
  const SubscriptionId id = next_id_++;
  subscriptions_.emplace(id, std::move(entry));
  return id;
}

void LcmTransport::Unsubscribe(SubscriptionId id) {
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard<std::mutex> lock(subscriptions_mutex_);
    auto it = subscriptions_.find(id);
    CRED_CHECK_ARG(it != subscriptions_.end(), "unknown subscription id " << id);
    entry = std::move(it->second);
    subscriptions_.erase(it);
  }
  lcm_unsubscribe(lcm_->getUnderlyingLCM(), entry->lcm_subscription);
  {
    // Waits for a call running on the dispatch thread; LCM may still start
    // one it had scheduled, which then sees !active.
    std::lock_guard<std::recursive_mutex> lock(entry->call_mutex);
    entry->active = false;
  }
  std::lock_guard<std::mutex> lock(subscriptions_mutex_);
  retired_.push_back(std::move(entry));
}

int LcmTransport::queue_capacity(SubscriptionId id) const {
  std::lock_guard<std::mutex> lock(subscriptions_mutex_);
  auto it = subscriptions_.find(id);
  CRED_CHECK_ARG(it != subscriptions_.end(), "unknown subscription id " << id);
  return it->second->queue_capacity;
}

bool LcmTransport::HandleOnce(int timeout_ms) {
  CRED_CHECK_ARG(timeout_ms >= 0, "negative timeout " << timeout_ms << " ms");
  CRED_CHECK_ARG(!t_in_handler, "HandleOnce called from inside a handler");
  CRED_CHECK_ARG(!running(), "HandleOnce called while the dispatch thread runs");
  std::lock_guard<std::mutex> lock(handle_mutex_);
  return HandleLocked(timeout_ms);
}

bool LcmTransport::HandleLocked(int timeout_ms) {
  {
    // Every retired entry was unsubscribed from LCM before the dispatch that
    // is about to start, so LCM holds no pointer to it any more.
    std::lock_guard<std::mutex> lock(subscriptions_mutex_);
    retired_.clear();
  }
  const int status = lcm_->handleTimeout(timeout_ms);
  if (status < 0) {
    throw TransportError("LCM handle failed on " + options_.url);
  }
  return status > 0;
}

void LcmTransport::Start() {
  std::lock_guard<std::mutex> lock(lifecycle_mutex_);
  if (dispatch_thread_.joinable()) return;
  stop_requested_ = false;
  running_ = true;
  dispatch_thread_ = std::thread([this] { DispatchLoop(); });
}

void LcmTransport::Stop() {
  stop_requested_ = true;
  if (t_in_handler) return;  // the dispatch thread cannot join itself
  std::lock_guard<std::mutex> lock(lifecycle_mutex_);
  if (dispatch_thread_.joinable()) dispatch_thread_.join();
  running_ = false;
}

void LcmTransport::DispatchLoop() {
  std::lock_guard<std::mutex> lock(handle_mutex_);
  while (!stop_requested_) {
    try {
      HandleLocked(options_.dispatch_poll_ms);
    } catch (const std::exception& e) {
      // A failing socket must not spin the CPU; keep trying, loudly.
      spdlog::error("{}", e.what());
      std::this_thread::sleep_for(std::chrono::milliseconds(options_.dispatch_poll_ms));
    }
  }
}

}  // namespace cred
