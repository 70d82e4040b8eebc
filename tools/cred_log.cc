// cred-log: LCM event logs in and out of session databases
// (services/recorder/lcm_log.h, docs/logs.md), e.g.
//   cred-log export --db cred-session.db -o session.lcmlog     # then lcm-logplayer session.lcmlog
//   cred-log import lcmlog-2026-12-15.00 --db imported.db      # a log lcm-logger wrote

#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "common/parse_flags.h"
#include "common/session_store.h"
#include "services/recorder/lcm_log.h"
#include "services/wire/message_authenticator.h"

namespace {

std::string Join(const std::vector<int>& rounds) {
  std::string text;
  for (const int r : rounds) text += (text.empty() ? "" : ", ") + std::to_string(r);
  return text;
}

int Export(const std::string& db, const std::string& output, const cred::LogExportOptions& options) {
  const cred::SessionStore store = cred::SessionStore::OpenReadOnly(db);
  const cred::LogExportSummary s = cred::ExportLcmLog(store, output, options);
  std::printf("Wrote %lld events (%lld bytes) of %d session%s to %s\n",
              static_cast<long long>(s.events), static_cast<long long>(s.bytes), s.sessions,
              s.sessions == 1 ? "" : "s", output.c_str());
  for (const auto& [channel, count] : s.per_channel)
    std::printf("  %-28s %lld\n", channel.c_str(), static_cast<long long>(count));
  return 0;
}

int Import(const std::string& log, const cred::LogImportOptions& options) {
  const cred::LogImportSummary s = cred::ImportLcmLog(log, options);
  std::printf("Read %lld events from %s into %s\n", static_cast<long long>(s.events), log.c_str(),
              options.db_path.c_str());
  std::printf("  rounds stored %lld, already stored %lld, refused or conflicting %lld\n",
              static_cast<long long>(s.rounds_committed), static_cast<long long>(s.rounds_duplicate),
              static_cast<long long>(s.rounds_failed));
  std::printf("  messages rejected %lld (malformed, invalid or from the wrong sender), failing their "
              "signature %lld, of other sessions %lld, on other channels %lld, taken unverified %lld\n",
              static_cast<long long>(s.rejected), static_cast<long long>(s.failed_signature),
              static_cast<long long>(s.foreign), static_cast<long long>(s.other_channels),
              static_cast<long long>(s.unverified));
  bool whole = true;
  for (const auto& session : s.sessions) {
    std::printf("Session %s: %s, %d of %d rounds stored", session.id.c_str(), session.status.c_str(),
                session.rounds_stored, session.num_rounds);
    if (!session.missing.empty()) std::printf("; missing rounds %s", Join(session.missing).c_str());
    if (!session.incomplete.empty())
      std::printf("; incomplete rounds (messages but no ROUND) %s", Join(session.incomplete).c_str());
    if (!session.detail.empty()) std::printf(" (%s)", session.detail.c_str());
    std::printf("\n");
    whole = whole && session.status == "completed";
  }
  if (s.sessions.empty()) std::printf("No session found in the log\n");
  return whole && !s.sessions.empty() ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cred-log: LCM event logs (the format of lcm-logger, lcm-logplayer and lcm-spy) in and "
               "out of cred session databases"};
  app.require_subcommand(1);

  std::string export_db, output;
  cred::LogExportOptions export_options;
  bool all = false, no_heartbeats = false;
  CLI::App* export_cmd = app.add_subcommand(
      "export",
      "Write a recorded session (or all) as an LCM log: the stored messages with their channels, "
      "bytes and receive times, so lcm-logplayer plays the session again and lcm-spy decodes it. "
      "Messages are written as stored: unsigned (a replay through a keyed bus needs cred-replay "
      "--key-file). The database is opened read-only");
  export_cmd->add_option("--db", export_db, "Session database (cred run, cred-recorder)")->required();
  export_cmd->add_option("--session", export_options.session_id,
                         "Session id (default: the newest session in the file)");
  export_cmd->add_flag("--all", all, "Every session of the file, in one log");
  export_cmd->add_option("-o,--output", output, "The LCM log file to write")->required();
  export_cmd->add_flag("--no-heartbeats", no_heartbeats,
                       "Leave out the heartbeats heard while the sessions ran");
  export_cmd->add_flag("--force", export_options.overwrite, "Replace an existing output file");

  std::string log, key_file;
  cred::LogImportOptions import_options;
  CLI::App* import_cmd = app.add_subcommand(
      "import",
      "Read an LCM log (from lcm-logger during a session, or from cred-log export) into a session "
      "database, through the recorder's own code: the same checks, rounds and completeness rule "
      "(a session is completed only if every round 1..N is stored, else incomplete with the "
      "missing rounds). Prints what it found. Exit status 0 when every session found is "
      "completed, 3 when one is not (running, incomplete, interrupted, aborted) or the log holds "
      "none, 2 on a bad flag, 1 on an error");
  import_cmd->add_option("log", log, "The LCM log file")->required();
  import_cmd->add_option("--db", import_options.db_path,
                         "Session database to write (created if absent; existing rounds are kept "
                         "and identical ones count as already stored)")
      ->required();
  import_cmd->add_option("--session", import_options.session_id, "Import only this session");
  import_cmd->add_option("--key-file", key_file,
                         "The session's key: signed messages are checked with it and those that "
                         "fail are not imported (docs/security.md)");
  import_cmd->add_flag("--unverified", import_options.unverified,
                       "Take signed messages without checking their signatures (the key of a "
                       "deploy/launch.sh session is removed when it ends)");

  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  try {
    if (*export_cmd) {
      if (all && !export_options.session_id.empty()) {
        std::fprintf(stderr, "cred-log export: --all and --session exclude each other\n");
        return 2;
      }
      export_options.heartbeats = !no_heartbeats;
      if (!all && export_options.session_id.empty()) {
        const auto sessions = cred::SessionStore::OpenReadOnly(export_db).ListSessions();
        if (sessions.empty()) {
          std::fprintf(stderr, "cred-log export: %s holds no session\n", export_db.c_str());
          return 1;
        }
        export_options.session_id = sessions.back().id;
      }
      return Export(export_db, output, export_options);
    }
    if (!key_file.empty()) import_options.key = cred::MessageAuthenticator::ReadKeyFile(key_file);
    return Import(log, import_options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred-log: %s\n", e.what());
    return 1;
  }
}
