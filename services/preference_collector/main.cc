// cred-preference-collector: shows queries and publishes the answers.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/parse_flags.h"
#include "services/preference_collector/preference_collector.h"
#include "services/wire/service_runner.h"

int main(int argc, char** argv) {
  CLI::App app{"cred-preference-collector: answers each QUERY, either as a simulated user with the "
               "session's ground-truth w, by asking a person at this terminal, or by showing "
               "the query on a web page a person answers in a browser"};
  cred::TransportFlags transport_flags;
  cred::PreferenceCollector::Options options;
  std::string user = "simulated";
  cred::AddTransportFlags(app, &transport_flags, std::string("default ") + cred::kDefaultUdpmUrl);
  app.add_option("--user", user,
                 "simulated: answer with the session's ground truth (noise from the session "
                 "config); terminal: ask at this terminal; web: serve the participant's page "
                 "(see --web-port)")
      ->capture_default_str()
      ->check(CLI::IsMember({"simulated", "terminal", "web"}));
  app.add_option("--session", options.session_filter,
                 "Answer only this session id (default: the first session announced, until it ends or its designer is silent for 15 s)");
  app.add_option("--user-think-ms", options.think_ms,
                 "simulated: wait this long before each answer, as a person thinks (for "
                 "measuring what the designer prepares meanwhile, cred run --speculate)")
      ->capture_default_str()
      ->check(CLI::Range(0, 3600000));
  cred::AddWebCollectorFlags(app, &options.web, &options.page);
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  if (user == "terminal") options.mode = cred::PreferenceCollector::Options::Mode::kTerminal;
  if (user == "web") options.mode = cred::PreferenceCollector::Options::Mode::kWeb;
  return cred::RunService("cred-preference-collector", [&](cred::Transport& transport) {
    cred::PreferenceCollector collector(transport, options);
    if (!collector.web_url().empty()) {
      spdlog::info("cred-preference-collector: the participant's page is at {}", collector.web_url());
    }
    cred::WaitForTerminationSignal();
  }, transport_flags);
}
