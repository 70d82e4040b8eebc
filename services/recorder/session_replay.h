#pragma once
// Replays a recorded session (DESIGN.md §7): republishes the raw messages the
// recorder stored, in the order they were received, on any LCM URL, at the
// recorded pace or faster. lcm-spy, a second recorder or any other subscriber
// then sees the session as it happened; the bytes are sent unchanged, so a
// recorder listening to a replay stores the same rounds again.

#include <atomic>
#include <cstdint>
#include <map>
#include <string>

#include "common/session_store.h"
#include "services/wire/transport.h"

namespace cred {

class SessionReplay {
 public:
  struct Options {
    // 1: the recorded pace; 10: ten times faster; 0: no waiting at all.
    double speed = 1.0;
    // Gaps between messages longer than this (at the replay's pace) are
    // shortened to it, so a person's minute of thinking does not stall a
    // replay. 0 keeps every gap.
    double max_gap_s = 2.0;
    // Only messages on channels matching this POSIX extended regular
    // expression (the whole name, as in LCM subscriptions) are sent.
    std::string channels = ".*";
  };

  struct Summary {
    int64_t messages = 0;     // published
    int64_t skipped = 0;      // stored but not on a matching channel
    int64_t bytes = 0;        // published
    double recorded_s = 0.0;  // from the first to the last stored message
    double wall_s = 0.0;      // the replay's own duration
    bool stopped = false;     // ended early by the stop flag
    std::map<std::string, int64_t> per_channel;  // published, by channel
  };

  // Throws InvalidArgument for a negative or non-finite speed or gap, or a
  // channel pattern that is not a valid regular expression.
  explicit SessionReplay(Options options);

  // Publishes session_id's stored messages on transport. Throws
  // InvalidArgument when the store holds no such session or the session has
  // no stored messages (recorded with keep_raw_messages off), TransportError
  // when publishing fails. `stop`, when given, is polled between messages and
  // while waiting.
  Summary Replay(const SessionStore& store, const std::string& session_id, Transport& transport,
                 const std::atomic<bool>* stop = nullptr) const;

 private:
  Options options_;
};

}  // namespace cred
