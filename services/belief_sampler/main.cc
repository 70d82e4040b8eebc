// cred-belief-sampler: owns the posterior over w of a session.

#include <CLI/CLI.hpp>

#include "common/parse_flags.h"
#include "services/belief_sampler/belief_sampler_service.h"
#include "services/wire/service_runner.h"

int main(int argc, char** argv) {
  CLI::App app{"cred-belief-sampler: on each PREFERENCE re-samples the belief over w (adaptive "
               "Metropolis) and publishes BELIEF; sampling options come from the session config"};
  cred::TransportFlags transport_flags;
  cred::BeliefSamplerService::Options options;
  cred::AddTransportFlags(app, &transport_flags, std::string("default ") + cred::kDefaultUdpmUrl);
  app.add_option("--session", options.session_filter,
                 "Serve only this session id (default: the first session announced, until it ends or its designer is silent for 15 s)");
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  return cred::RunService("cred-belief-sampler", [&](cred::Transport& transport) {
    cred::BeliefSamplerService service(transport, options);
    cred::WaitForTerminationSignal();
  }, transport_flags);
}
