#pragma once
// Which session a belief sampler or preference collector serves
// (docs/security.md, "Session binding"): the first whose SESSION_START it
// accepts, or the one --session names, until that session ends. It ends when
// its SESSION_END is heard, or when its designer has not re-announced it for
// release_after: the designer re-sends SESSION_START at least every second
// (docs/protocol.md), so a silence that long means it is gone, and a lost
// SESSION_END must not keep the service from the lab's next session.
// Not thread-safe: the owner's mutex guards it.

#include <chrono>
#include <string>

namespace cred {

class SessionBinding {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::milliseconds kDefaultReleaseAfter{15000};

  explicit SessionBinding(std::chrono::milliseconds release_after = kDefaultReleaseAfter)
      : release_after_(release_after) {}

  const std::string& session_id() const { return session_id_; }
  bool bound() const { return !session_id_.empty(); }

  // Whether a SESSION_START of another session may take the service over.
  bool Free(Clock::time_point now = Clock::now()) const {
    return session_id_.empty() || ended_ || now - last_announced_ > release_after_;
  }
  // Bound to session_id from now on (its SESSION_START was accepted).
  void Bind(const std::string& session_id, Clock::time_point now = Clock::now()) {
    session_id_ = session_id;
    ended_ = false;
    last_announced_ = now;
  }
  // The bound session's designer re-announced it.
  void Announced(Clock::time_point now = Clock::now()) { last_announced_ = now; }
  // The bound session's SESSION_END was heard.
  void End() { ended_ = true; }
  bool ended() const { return ended_; }

 private:
  std::chrono::milliseconds release_after_;
  std::string session_id_;
  bool ended_ = false;
  Clock::time_point last_announced_{};
};

}  // namespace cred
