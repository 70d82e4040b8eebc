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
#include "common/parse_flags.h"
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
      "sees the session again. The bytes are sent unchanged; the heartbeats heard while the\n"
      "session ran go with it. The file is opened read-only (read-only media work; a missing\n"
      "file is an error, never created).\n"
      "Losing nothing: the replay never sends faster than --max-rate (a burst beyond what the\n"
      "receivers drain overflows their kernel buffers and datagrams vanish silently), and after\n"
      "each SESSION_START, ROUND and SESSION_END it waits for a listening recorder's\n"
      "acknowledgement, re-sending the round when none comes. With a recorder on the same host\n"
      "every round is stored at any --speed; a slower recorder (another host, a busy disk) slows\n"
      "the replay down instead of losing rounds. Subscribers that acknowledge nothing (lcm-spy)\n"
      "get the rate limit only. Exit status: 0 when every acknowledgement came (or no recorder\n"
      "listened), 3 when a listening recorder did not acknowledge something after the re-sends,\n"
      "130 when stopped by Ctrl-C."};
  std::string db, session_id;
  cred::TransportFlags transport_flags;
  bool list = false, no_heartbeats = false, no_confirm = false;
  double max_rate_mb = 20.0;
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
  app.add_option("--max-rate", max_rate_mb,
                 "Never faster than this many MB per second, whatever --speed (0: no limit). Without "
                 "acknowledgements a recorder on the same 2-core host lost datagrams from about 250 MB/s")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--channels", options.channels,
                 "Only channels matching this regular expression (as LCM subscriptions match)")
      ->capture_default_str();
  app.add_flag("--no-heartbeats", no_heartbeats, "Leave out the heartbeats heard while the session ran");
  app.add_flag("--no-confirm", no_confirm,
               "Do not wait for a recorder's acknowledgements (nor re-send)");
  app.add_option("--ack-timeout-ms", options.ack_timeout_ms,
                 "How long to wait for an acknowledgement before re-sending")
      ->capture_default_str()
      ->check(CLI::Range(1, 60000));
  app.add_option("--resends", options.resends,
                 "Re-sends of a round (or start, or end) no recorder acknowledged. When the "
                 "first is never acknowledged, no recorder listens and the replay stops waiting")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  cred::AddTransportFlags(app, &transport_flags,
                          std::string("to publish on; default ") + cred::kDefaultUdpmUrl);
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  options.max_bytes_per_s = 1e6 * max_rate_mb;
  options.heartbeats = !no_heartbeats;
  options.confirm = !no_confirm;

  try {
    const cred::SessionStore store = cred::SessionStore::OpenReadOnly(db);
    const std::vector<cred::SessionRecord> sessions = store.ListSessions();
    if (list) {
      for (const auto& s : sessions)
        std::printf("%s  %s  %s  seed %llu  %s  %d rounds stored\n", s.id.c_str(), s.domain.c_str(),
                    s.method.c_str(), static_cast<unsigned long long>(s.seed),
                    cred::SessionStatusName(s.status).c_str(),
                    static_cast<int>(store.CountRounds(s.id)));
      return 0;
    }
    CRED_CHECK_ARG(!sessions.empty(), db << " holds no session");
    if (session_id.empty()) session_id = sessions.back().id;
    const cred::SessionReplay replay(options);
    const cred::LcmTransport::Options transport_options =
        cred::TransportOptionsFromFlags(transport_flags, cred::kDefaultUdpmUrl);
    const std::string& url = transport_options.url;
    cred::LcmTransport transport(transport_options);
    transport.Start();  // hears the recorders' acknowledgements
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    std::printf("Replaying %s from %s on %s at speed %g...\n", session_id.c_str(), db.c_str(), url.c_str(),
                options.speed);
    std::fflush(stdout);
    const cred::SessionReplay::Summary s = replay.Replay(store, session_id, transport, &g_stop);
    transport.Stop();
    std::printf("%s %lld messages (%lld bytes, %lld of them re-sent) in %.1f s; recorded over %.1f s; "
                "%lld on other channels skipped\n",
                s.stopped ? "Stopped after" : "Replayed", static_cast<long long>(s.messages),
                static_cast<long long>(s.bytes), static_cast<long long>(s.resent), s.wall_s,
                s.recorded_s, static_cast<long long>(s.skipped));
    for (const auto& [channel, count] : s.per_channel)
      std::printf("  %-28s %lld\n", channel.c_str(), static_cast<long long>(count));
    if (!options.confirm) {
      std::printf("Acknowledgements not awaited (--no-confirm)\n");
    } else if (!s.recorder_heard) {
      std::printf("No recorder acknowledged anything: nothing is confirmed stored\n");
    } else {
      std::printf("A recorder acknowledged %lld session starts, rounds and ends; %zu unacknowledged%s\n",
                  static_cast<long long>(s.confirmed), s.unconfirmed.size(),
                  s.unconfirmed.empty() ? "" : ":");
      for (const std::string& what : s.unconfirmed) std::printf("  %s\n", what.c_str());
    }
    if (s.stopped) return 130;
    return s.unconfirmed.empty() ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred-replay: %s\n", e.what());
    return 1;
  }
}
