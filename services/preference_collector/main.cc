// cred-preference-collector: shows queries and publishes the answers.

#include <CLI/CLI.hpp>

#include "services/preference_collector/preference_collector.h"
#include "services/wire/service_runner.h"

int main(int argc, char** argv) {
  CLI::App app{"cred-preference-collector: answers each QUERY, either as a simulated user with the "
               "session's ground-truth w or by asking a person at this terminal"};
  cred::TransportFlags transport_flags;
  cred::PreferenceCollector::Options options;
  std::string user = "simulated";
  cred::AddTransportFlags(app, &transport_flags, std::string("default ") + cred::kDefaultUdpmUrl);
  app.add_option("--user", user,
                 "simulated: answer with the session's ground truth (noise from the session "
                 "config); terminal: ask at this terminal")
      ->capture_default_str()
      ->check(CLI::IsMember({"simulated", "terminal"}));
  app.add_option("--session", options.session_filter,
                 "Answer only this session id (default: the first session announced, until it ends)");
  CLI11_PARSE(app, argc, argv);
  if (user == "terminal") options.mode = cred::PreferenceCollector::Options::Mode::kTerminal;
  return cred::RunService("cred-preference-collector", [&](cred::Transport& transport) {
    cred::PreferenceCollector collector(transport, options);
    cred::WaitForTerminationSignal();
  }, transport_flags);
}
