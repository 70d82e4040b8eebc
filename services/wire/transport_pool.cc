#include "services/wire/transport_pool.h"

#include <utility>

namespace cred {

bool IsPlanUrl(const std::string& url) {
  return url.empty() || (url.rfind("udpm://", 0) == 0 && url.size() <= 256 &&
                         url.find_first_of(" \t\r\n") == std::string::npos);
}

TransportPool::~TransportPool() {
  for (auto& [url, transport] : opened_) transport->Stop();
}

Transport& TransportPool::For(const std::string& url) {
  if (url.empty() || url == session_.url()) return session_;
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = opened_.find(url); it != opened_.end()) return *it->second;
  if (auto it = failed_.find(url); it != failed_.end()) throw TransportError(it->second);
  CRED_CHECK_ARG(static_cast<int>(opened_.size()) < kMaxTransports,
                 "cannot open '" << url << "' for plan traffic: " << kMaxTransports
                                 << " plan transports are open already");
  try {
    auto [it, inserted] = opened_.emplace(url, session_.OpenSibling(url));
    return *it->second;
  } catch (const TransportError& e) {
    if (failed_.size() < static_cast<size_t>(kMaxTransports)) failed_.emplace(url, e.what());
    throw;
  }
}

int TransportPool::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(opened_.size());
}

}  // namespace cred
