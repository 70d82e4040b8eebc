// cred-recorder: persists every query round (and every raw message) of the
// sessions it hears to a SQLite file.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/parse_flags.h"
#include "services/recorder/recorder.h"
#include "services/wire/service_runner.h"

int main(int argc, char** argv) {
  CLI::App app{"cred-recorder: hears every CRED_ channel and writes each completed round to a "
               "SQLite file in one transaction, with the raw messages for exact replay"};
  cred::TransportFlags transport_flags;
  cred::Recorder::Options options;
  options.db_path = "cred-session.db";
  cred::AddTransportFlags(app, &transport_flags, std::string("default ") + cred::kDefaultUdpmUrl);
  app.add_option("--db", options.db_path, "SQLite file (created if absent; resumed if present)")
      ->capture_default_str();
  app.add_option("--session", options.session_id, "Record only this session id (default: all)");
  app.add_flag("!--no-raw", options.keep_raw_messages, "Do not keep the raw messages");
  int niceness = 10;
  app.add_option("--nice", niceness,
                 "Lower this process's CPU priority by N nice levels at start (0 keeps it). The "
                 "recorder is off a round's critical path (the designer runs up to 4 rounds ahead "
                 "of its acknowledgements), so on a busy host the threads that are on it (the "
                 "designer, the planner workers, and the messages between them) go first; at 19 "
                 "a host whose cores are all busy delays its acknowledgements past the "
                 "designer's 100 ms re-send")
      ->capture_default_str()
      ->check(CLI::Range(0, 19));
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  errno = 0;
  if (niceness > 0 && nice(niceness) == -1 && errno != 0) {
    spdlog::warn("cred-recorder: --nice {}: {}; running at the priority it was started with",
                 niceness, std::strerror(errno));
  }
  return cred::RunService("cred-recorder", [&](cred::Transport& transport) {
    cred::Recorder recorder(transport, options);
    cred::WaitForTerminationSignal();
    recorder.Flush();
  }, transport_flags);
}
