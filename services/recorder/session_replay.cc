#include "services/recorder/session_replay.h"

#include <regex.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "common/check.h"

namespace cred {
namespace {

// LCM matches channels with POSIX extended regular expressions against the
// whole name; the replay filters the same way.
class ChannelPattern {
 public:
  explicit ChannelPattern(const std::string& pattern) {
    const std::string anchored = "^(" + pattern + ")$";
    const int rc = regcomp(&regex_, anchored.c_str(), REG_EXTENDED | REG_NOSUB);
    if (rc != 0) {
      char message[256];
      regerror(rc, &regex_, message, sizeof message);
      CRED_CHECK_ARG(false, "channel pattern '" << pattern << "' is not a valid regular expression: "
                                                << message);
    }
  }
  ~ChannelPattern() { regfree(&regex_); }
  ChannelPattern(const ChannelPattern&) = delete;
  ChannelPattern& operator=(const ChannelPattern&) = delete;
  bool Matches(const std::string& channel) const {
    return regexec(&regex_, channel.c_str(), 0, nullptr, 0) == 0;
  }

 private:
  regex_t regex_;
};

}  // namespace

SessionReplay::SessionReplay(Options options) : options_(std::move(options)) {
  CRED_CHECK_ARG(std::isfinite(options_.speed) && options_.speed >= 0.0,
                 "speed = " << options_.speed << " must be >= 0 (0: as fast as possible)");
  CRED_CHECK_ARG(std::isfinite(options_.max_gap_s) && options_.max_gap_s >= 0.0,
                 "max_gap_s = " << options_.max_gap_s << " must be >= 0 (0: keep every gap)");
  ChannelPattern check(options_.channels);
}

SessionReplay::Summary SessionReplay::Replay(const SessionStore& store, const std::string& session_id,
                                             Transport& transport, const std::atomic<bool>* stop) const {
  CRED_CHECK_ARG(store.LoadSession(session_id).has_value(),
                 "no session '" << session_id << "' in " << store.path());
  const std::vector<RawMessage> messages = store.LoadMessages(session_id);
  CRED_CHECK_ARG(!messages.empty(), "session '" << session_id << "' in " << store.path()
                                                << " has no stored messages (recorded without raw messages?)");
  const ChannelPattern pattern(options_.channels);
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  Summary summary;
  summary.recorded_s = 1e-6 * static_cast<double>(messages.back().utime - messages.front().utime);
  // Each message is due at the replay time of its recorded offset, with long
  // gaps shortened: the schedule accumulates the (capped) gaps.
  double due_s = 0.0;
  int64_t previous_utime = messages.front().utime;
  for (const RawMessage& m : messages) {
    if (stop != nullptr && stop->load()) {
      summary.stopped = true;
      break;
    }
    if (!pattern.Matches(m.channel)) {
      ++summary.skipped;
      continue;
    }
    if (options_.speed > 0.0) {
      double gap_s = 1e-6 * static_cast<double>(std::max<int64_t>(0, m.utime - previous_utime)) /
                     options_.speed;
      if (options_.max_gap_s > 0.0) gap_s = std::min(gap_s, options_.max_gap_s);
      due_s += gap_s;
      previous_utime = m.utime;
      const auto due = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due_s));
      // Sleep in short slices so a stop request is honoured promptly.
      while (Clock::now() < due && !(stop != nullptr && stop->load()))
        std::this_thread::sleep_for(std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(50)));
      if (stop != nullptr && stop->load()) {
        summary.stopped = true;
        break;
      }
    }
    transport.Publish(m.channel, m.bytes.data(), m.bytes.size());
    ++summary.messages;
    summary.bytes += static_cast<int64_t>(m.bytes.size());
    ++summary.per_channel[m.channel];
  }
  summary.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

}  // namespace cred
