#pragma once
// The subscriptions of one service, undone together when it is destroyed, so
// no handler can run on a half-destroyed service.

#include <string>
#include <vector>

#include "services/wire/transport.h"

namespace cred {

class Subscriptions {
 public:
  explicit Subscriptions(Transport& transport) : transport_(transport) {}
  ~Subscriptions() { Clear(); }
  Subscriptions(const Subscriptions&) = delete;
  Subscriptions& operator=(const Subscriptions&) = delete;

  template <class T, class F>
  void Add(const std::string& channel, F&& handler) {
    ids_.push_back(transport_.Subscribe<T>(
        channel, Transport::Handler<T>([h = std::forward<F>(handler)](const T& m, const RawView&) {
          h(m);
        })));
  }
  // Unsubscribes all; afterwards no handler of this set runs.
  void Clear() {
    for (SubscriptionId id : ids_) transport_.Unsubscribe(id);
    ids_.clear();
  }

 private:
  Transport& transport_;
  std::vector<SubscriptionId> ids_;
};

}  // namespace cred
