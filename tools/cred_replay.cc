// cred-replay: republishes a recorded session on LCM (services/recorder/session_replay.h)
// so lcm-spy, a second recorder or any subscriber sees it again, e.g.
//   cred-replay --db cred-session.db --speed 5
//   cred-replay --db cred-session.db --list

#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "common/check.h"
#include "common/session_store.h"
#include "services/wire/cli.h"
#include "services/recorder/session_replay.h"
#include "services/wire/transport.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Republishes the raw LCM messages of a recorded session (the recorder's SQLite file) in the\n"
      "order they were received, at the recorded pace or faster, so lcm-spy or a second recorder\n"
      "sees the session again. The bytes are sent unchanged. Ctrl-C stops the replay."};
  std::string db, session_id;
  cred::TransportFlags transport_flags;
  bool list = false;
  cred::SessionReplay::Options options;
  app.add_option("--db", db, "SQLite file written by cred run or cred-recorder")->required();
  app.add_option("--session", session_id, "Session id (default: the newest session in the file)");
  app.add_flag("--list", list, "List the file's sessions and exit");
  app.add_option("--speed", options.speed, "Pace: 1 as recorded, 10 ten times faster, 0 no waiting")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-gap", options.max_gap_s,
                 "Longest pause between two messages, seconds at the replay's pace (0: keep all)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--channels", options.channels,
                 "Only channels matching this regular expression (as LCM subscriptions match)")
      ->capture_default_str();
  cred::AddTransportFlags(app, &transport_flags,
                          std::string("to publish on; default ") + cred::kDefaultUdpmUrl);
  CLI11_PARSE(app, argc, argv);

  try {
    const cred::SessionStore store = cred::SessionStore::Open(db);
    const std::vector<cred::SessionRecord> sessions = store.ListSessions();
    if (list) {
      for (const auto& s : sessions)
        std::printf("%s  %s  %s  seed %llu  %s  %d rounds stored\n", s.id.c_str(), s.domain.c_str(),
                    s.method.c_str(), static_cast<unsigned long long>(s.seed),
                    cred::SessionStatusName(s.status).c_str(),
                    static_cast<int>(store.LoadRounds(s.id).size()));
      return 0;
    }
    CRED_CHECK_ARG(!sessions.empty(), db << " holds no session");
    if (session_id.empty()) session_id = sessions.back().id;
    const cred::SessionReplay replay(options);
    const cred::LcmTransport::Options transport_options =
        cred::TransportOptionsFromFlags(transport_flags, cred::kDefaultUdpmUrl);
    const std::string& url = transport_options.url;
    cred::LcmTransport transport(transport_options);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    std::printf("Replaying %s from %s on %s at speed %g...\n", session_id.c_str(), db.c_str(), url.c_str(),
                options.speed);
    std::fflush(stdout);
    const cred::SessionReplay::Summary s = replay.Replay(store, session_id, transport, &g_stop);
    std::printf("%s %lld messages (%lld bytes) in %.1f s; recorded over %.1f s; %lld on other channels skipped\n",
                s.stopped ? "Stopped after" : "Replayed", static_cast<long long>(s.messages),
                static_cast<long long>(s.bytes), s.wall_s, s.recorded_s, static_cast<long long>(s.skipped));
    for (const auto& [channel, count] : s.per_channel)
      std::printf("  %-28s %lld\n", channel.c_str(), static_cast<long long>(count));
    return s.stopped ? 130 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred-replay: %s\n", e.what());
    return 1;
  }
}
