#pragma once
// The message transport the CRED services talk through, in the spirit of
// Drake's DrakeLcmInterface: services take a Transport&, so the same classes
// run together in one process on LCM's memq:// provider (tests, `cred run`)
// and as separate processes on udpm:// multicast.
//
// Threading: one dispatch thread (Start()/Stop(), or HandleOnce() called by
// the owner) runs every handler, one at a time; handlers should hand heavy
// work to their own threads. Publish, Subscribe and Unsubscribe may be called
// from any thread, including from inside a handler.
//
// Typed use:
//   transport.Subscribe<belief_t>(channels::kBelief,
//       [&](const belief_t& belief, const RawView& raw) { ... });
//   transport.Publish(channels::kBelief, belief);
// Bytes that do not decode as the subscribed type are never passed to the
// handler: they go to the error handler (default: logged) with the channel
// and the reason. Exceptions thrown by handlers are caught and reported the
// same way; nothing propagates through LCM's C dispatch.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <array>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "common/check.h"
#include "services/wire/message_authenticator.h"
#include "services/wire/messages.h"

namespace lcm {
class LCM;
}
struct _lcm_recv_buf_t;
typedef struct _lcm_recv_buf_t lcm_recv_buf_t;

namespace cred {

// The transport could not be created or could not send.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One received message. Valid only during the handler call: copy what you keep.
struct RawView {
  std::string_view channel;
  const uint8_t* data = nullptr;
  size_t size = 0;
  int64_t recv_utime = 0;  // microseconds since the Unix epoch
};

using SubscriptionId = int64_t;

// "" when raw decodes as exactly one T (fingerprint, lengths, no trailing
// bytes), else why not. Never throws: what lcm-gen's decoder would crash on
// is refused first (CheckEncoding, messages.h), and the std::length_error /
// std::bad_alloc it throws on negative lengths is caught.
// Typed subscriptions use it; so can a raw handler that decodes by channel.
template <class T>
std::string DecodeMessage(const RawView& raw, T* message);

class Transport {
 public:
  using RawHandler = std::function<void(const RawView&)>;
  template <class T>
  using Handler = std::function<void(const T&, const RawView&)>;
  // (channel, reason): a message dropped before or by its handler.
  using ErrorHandler = std::function<void(const std::string&, const std::string&)>;

  // LCM's own default is 30 and a full queue drops *new* messages; a round's
  // burst of plan results or a slow handler must not lose any.
  static constexpr int kDefaultQueueCapacity = 1000;
  // LCM_MAX_CHANNEL_NAME_LENGTH.
  static constexpr size_t kMaxChannelLength = 63;

  virtual ~Transport() = default;
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  virtual std::string url() const = 0;

  // A new transport on another URL with this one's settings (session key,
  // dispatch poll), not started: what plan traffic on groups of its own uses
  // (TransportPool). Throws TransportError when url cannot be opened.
  virtual std::unique_ptr<Transport> OpenSibling(const std::string& url) const = 0;

  // Sends size bytes on channel. Throws InvalidArgument for an empty or too
  // long channel name, TransportError when the provider fails to send.
  void Publish(const std::string& channel, const void* data, size_t size);

  // Encodes and sends message. Throws InvalidArgument when the message's
  // array counts disagree with its arrays (CheckShape).
  template <class T>
  void Publish(const std::string& channel, const T& message);

  // Calls handler for every message on channel (a POSIX extended regular
  // expression matched against the whole name, as in LCM: "CRED_.*" works).
  // queue_capacity bounds the messages waiting for this handler; beyond it
  // LCM drops new ones. Throws InvalidArgument for a bad channel or a
  // capacity < 1.
  SubscriptionId Subscribe(const std::string& channel, RawHandler handler,
                           int queue_capacity = kDefaultQueueCapacity);

  // Decodes every message on channel as T; see the file comment.
  template <class T>
  SubscriptionId Subscribe(const std::string& channel, Handler<T> handler,
                           int queue_capacity = kDefaultQueueCapacity);

  // After Unsubscribe returns, the handler is not called again and is not
  // running on another thread (it may still be running on this thread when
  // called from inside it). Throws InvalidArgument for an unknown id.
  virtual void Unsubscribe(SubscriptionId id) = 0;

  // The queue capacity in force for a subscription.
  virtual int queue_capacity(SubscriptionId id) const = 0;

  // Dispatches at most one message, waiting up to timeout_ms for it. Returns
  // true when a message was dispatched. Not while the dispatch thread runs,
  // and not from inside a handler (InvalidArgument).
  virtual bool HandleOnce(int timeout_ms) = 0;

  // Starts / stops the dispatch thread. Both are idempotent; Stop() called
  // from a handler only asks the thread to stop.
  virtual void Start() = 0;
  virtual void Stop() = 0;
  virtual bool running() const = 0;

  // Replaces the default error handler (a spdlog warning). Thread-safe.
  void SetErrorHandler(ErrorHandler handler);
  // Reports a dropped message to the error handler and counts it.
  void ReportError(const std::string& channel, const std::string& reason);
  int64_t errors_reported() const { return errors_reported_.load(); }

 protected:
  Transport() = default;
  static void CheckChannel(const std::string& channel);
  virtual void DoPublish(const std::string& channel, const void* data, size_t size) = 0;
  virtual SubscriptionId DoSubscribe(const std::string& channel, RawHandler handler,
                                     int queue_capacity) = 0;

 private:
  std::mutex error_mutex_;
  ErrorHandler error_handler_;
  std::atomic<int64_t> errors_reported_{0};
};

// Transport over lcm::LCM.
class LcmTransport final : public Transport {
 public:
  struct Options {
    // memq:// (one process), udpm://239.255.76.67:7667?ttl=0 (this host), ...
    std::string url = "memq://";
    // How long the dispatch thread waits for a message before checking
    // whether Stop() was called; bounds Stop()'s latency.
    int dispatch_poll_ms = 50;
    // The session key: every message published is signed, and only messages
    // signed with it reach a handler (services/wire/message_authenticator.h).
    std::optional<MessageAuthenticator::Key> key;
  };

  // Throws TransportError naming the URL when LCM cannot be created (unknown
  // provider, malformed URL, no multicast route for udpm).
  explicit LcmTransport(Options options);
  explicit LcmTransport(const std::string& url);
  ~LcmTransport() override;

  std::string url() const override { return options_.url; }
  std::unique_ptr<Transport> OpenSibling(const std::string& url) const override;
  void Unsubscribe(SubscriptionId id) override;
  int queue_capacity(SubscriptionId id) const override;
  bool HandleOnce(int timeout_ms) override;
  void Start() override;
  void Stop() override;
  bool running() const override { return running_.load(); }
  // Whether messages are signed and checked, and what the checks dropped.
  bool authenticated() const { return authenticator_ != nullptr; }
  MessageAuthenticator::Stats authentication_stats() const;

  struct Entry;  // one subscription; defined in transport.cc

 protected:
  void DoPublish(const std::string& channel, const void* data, size_t size) override;
  SubscriptionId DoSubscribe(const std::string& channel, RawHandler handler,
                             int queue_capacity) override;

 private:
  // Requires handle_mutex_.
  bool HandleLocked(int timeout_ms);
  void DispatchLoop();

  Options options_;
  std::unique_ptr<MessageAuthenticator> authenticator_;
  // The verdict on the message being dispatched: LCM hands the same buffer to
  // every subscription of its channel, and only the first may check it (the
  // replay window would refuse the others). Dispatch thread only.
  struct Verdict {
    const void* data = nullptr;
    int64_t recv_utime = 0;
    std::array<uint8_t, 32> mac{};
    std::optional<size_t> body;
  } verdict_;
  int64_t last_rejection_log_utime_ = 0;  // rejections are logged at most once a second
  int64_t rejections_unlogged_ = 0;
  // Checks an incoming message; the size without the trailer, or nullopt.
  std::optional<size_t> Authenticate(const char* channel, const lcm_recv_buf_t* buffer);
  // Subscriptions outlive lcm_ (declared first, destroyed last): LCM's C
  // side holds raw pointers to them until lcm_destroy.
  mutable std::mutex subscriptions_mutex_;
  std::map<SubscriptionId, std::shared_ptr<Entry>> subscriptions_;
  // Unsubscribed entries LCM may still call into during a dispatch already
  // under way; freed at the start of the next HandleLocked.
  std::vector<std::shared_ptr<Entry>> retired_;
  SubscriptionId next_id_ = 1;

  std::unique_ptr<lcm::LCM> lcm_;
  std::mutex publish_mutex_;
  std::mutex handle_mutex_;
  std::thread dispatch_thread_;
  std::mutex lifecycle_mutex_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> running_{false};
};

// ---------------------------------------------------------------- templates

template <class T>
std::string DecodeMessage(const RawView& raw, T* message) {
  const std::string type = std::string("cred.") + T::getTypeName();
  if (raw.size < 8) {
    return "truncated: " + std::to_string(raw.size) + " bytes cannot hold a " + type;
  }
  uint64_t fingerprint = 0;
  for (int i = 0; i < 8; ++i) fingerprint = (fingerprint << 8) | raw.data[i];
  if (fingerprint != static_cast<uint64_t>(T::getHash())) {
    return "not a " + type + " (type fingerprint mismatch)";
  }
  if (std::string bad = CheckEncoding(T::getTypeName(), raw.data + 8, raw.size - 8);
      !bad.empty()) {
    return "malformed " + type + ": " + bad;
  }
  int decoded = -1;
  try {
    decoded = message->decode(raw.data, 0, static_cast<int>(raw.size));
  } catch (const std::exception& e) {
    return "malformed " + type + ": array or string length out of range (" + e.what() + ")";
  }
  if (decoded < 0) {
    return "malformed " + type + ": truncated or inconsistent lengths in " +
           std::to_string(raw.size) + " bytes";
  }
  if (static_cast<size_t>(decoded) != raw.size) {
    return "malformed " + type + ": " + std::to_string(raw.size - decoded) +
           " bytes after the message";
  }
  return "";
}

template <class T>
void Transport::Publish(const std::string& channel, const T& message) {
  const std::string shape = CheckShape(message);
  CRED_CHECK_ARG(shape.empty(),
                 "cannot publish a " << T::getTypeName() << " on " << channel << ": " << shape);
  const int size = message.getEncodedSize();
  std::vector<uint8_t> buffer(static_cast<size_t>(size));
  if (message.encode(buffer.data(), 0, size) != size) {
    throw TransportError(std::string("encoding a ") + T::getTypeName() + " for " + channel +
                         " failed");
  }
  Publish(channel, buffer.data(), buffer.size());
}

template <class T>
SubscriptionId Transport::Subscribe(const std::string& channel, Handler<T> handler,
                                    int queue_capacity) {
  CRED_CHECK_ARG(static_cast<bool>(handler), "empty handler for " << channel);
  return Subscribe(
      channel,
      [this, handler = std::move(handler)](const RawView& raw) {
        T message{};
        const std::string error = DecodeMessage(raw, &message);
        if (!error.empty()) {
          ReportError(std::string(raw.channel), error);
          return;
        }
        handler(message, raw);
      },
      queue_capacity);
}

}  // namespace cred
