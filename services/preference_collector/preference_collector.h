#pragma once
// Preference collector: shows each QUERY to whoever answers and publishes the
// PREFERENCE. Answerers: a simulated user that answers with the session's
// ground-truth w (SESSION_START's true_w; noiseless or Boltzmann-rational as
// the session config's user says), or a person at a terminal who sees both
// options' features and types A or B.
//
// Idempotent (docs/protocol.md): the designer re-sends the QUERY of the open
// round until it hears the answer. A query already answered gets the same
// PREFERENCE again (the answer may have been lost); one being answered is
// ignored, so a person is asked once. Simulated answers depend only on the
// user's seed and the round, so a restarted collector answers alike.

#include <cstdio>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>
#include <string>

#include "common/likelihood.h"
#include "common/users.h"
#include "services/wire/heartbeat.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/subscriptions.h"
#include "services/wire/transport.h"
#include "services/wire/work_queue.h"

namespace cred {

class PreferenceCollector {
 public:
  struct Options {
    std::string sender = kCollectorSender;
    enum class Mode { kSimulated, kTerminal };
    Mode mode = Mode::kSimulated;
    std::istream* in = nullptr;   // terminal input (default std::cin)
    std::ostream* out = nullptr;  // terminal output (default std::cout)
    // Only this session is answered; empty: the first SESSION_START heard,
    // until that session's SESSION_END.
    std::string session_filter;
    int heartbeat_period_ms = 500;
  };

  PreferenceCollector(Transport& transport, Options options);
  ~PreferenceCollector();
  PreferenceCollector(const PreferenceCollector&) = delete;
  PreferenceCollector& operator=(const PreferenceCollector&) = delete;

  int64_t answered() const;
  int64_t rejected() const;

 private:
  void OnSessionStart(const session_start_t& start);
  void OnQuery(const query_t& query);
  void OnSessionEnd(const session_end_t& end);
  void Answer(const query_t& query);
  // Asks at the terminal until it reads A or B; nullopt at end of input.
  std::optional<cred::Answer> AskPerson(const query_t& query);

  Transport& transport_;
  Options options_;
  HeaderStamper stamper_;
  std::unique_ptr<WorkQueue> queue_;
  mutable std::mutex mutex_;
  std::string session_id_;
  bool session_ended_ = false;  // its SESSION_END was heard: another session may start
  std::vector<std::string> feature_names_;
  int last_round_answered_ = 0;          // the latest round asked (answered or being answered)
  std::optional<preference_t> last_answer_;  // the answer to it, once given
  int64_t answered_ = 0;
  int64_t rejected_ = 0;
  std::unique_ptr<SimulatedUser> user_;
  MessageValidator validator_;  // sizes, dimensions, finite values
  Subscriptions subscriptions_;
  std::unique_ptr<Heartbeater> heartbeat_;  // last: stops first
};

}  // namespace cred
