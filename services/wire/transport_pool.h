#pragma once
// The transports a service sends plan traffic on (docs/pipeline.md, "Plan
// traffic"): the session's own, and one per other URL a peer names (a
// worker's plan_url, a request's reply_url), opened on first use with the
// session transport's settings and kept until the pool goes. udpm delivers a
// datagram to every process bound to its group and port, so plan traffic on
// ports of its own wakes only the processes it is for.
//
// Transports the pool opens are not started: one only published on never
// binds its port (LCM sets up receiving on the first subscription), so the
// sender does not hear what it sends. A caller that subscribes starts it.

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "services/wire/transport.h"

namespace cred {

// Where plan traffic may go: "" (the session transport) or a udpm:// URL of
// at most 256 bytes without whitespace, which a process elsewhere can reach.
// The validator holds plan_url and reply_url on the wire to it.
bool IsPlanUrl(const std::string& url);

class TransportPool {
 public:
  // Bounds the sockets a stream of distinct URLs could make the pool open.
  static constexpr int kMaxTransports = 256;

  // The session transport must outlive the pool.
  explicit TransportPool(Transport& session) : session_(session) {}
  ~TransportPool();
  TransportPool(const TransportPool&) = delete;
  TransportPool& operator=(const TransportPool&) = delete;

  Transport& session() const { return session_; }

  // "" or the session's URL: the session transport; otherwise the transport
  // for url, opened now if it is new. Throws TransportError when url cannot
  // be opened (again on every later call for it, without retrying) and
  // InvalidArgument when kMaxTransports are open already. Thread-safe.
  Transport& For(const std::string& url);

  int size() const;  // transports opened, not counting the session's

 private:
  Transport& session_;
  mutable std::mutex mutex_;
  std::map<std::string, std::unique_ptr<Transport>> opened_;
  std::map<std::string, std::string> failed_;  // url → why it could not be opened
};

}  // namespace cred
