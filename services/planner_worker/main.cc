// cred-planner-worker: one planner worker process. Run as many as there are
// cores (or hosts); each needs a distinct --worker-id.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/parse_flags.h"
#include "domains/registry.h"
#include "services/wire/cli.h"
#include "services/planner_worker/planner_worker.h"
#include "services/wire/service_runner.h"

int main(int argc, char** argv) {
  CLI::App app{"cred-planner-worker: plans trajectories for the PLAN_REQUESTs addressed to its "
               "worker id and announces itself with heartbeats"};
  cred::DomainFlags domain_flags;
  cred::TransportFlags transport_flags;
  cred::PlannerWorker::Options options;
  cred::AddDomainFlags(app, &domain_flags);
  cred::AddTransportFlags(app, &transport_flags, std::string("default ") + cred::kDefaultUdpmUrl);
  app.add_option("--worker-id", options.worker_id, "This worker's id (unique in the session)")
      ->capture_default_str();
  app.add_option("--plan-url", options.plan_url,
                 "A udpm:// URL (a group and port of this worker's own) to take PLAN_REQUESTs on, "
                 "announced in the heartbeats so the designer sends them there; only this worker "
                 "then wakes for them (docs/pipeline.md, \"Plan traffic\"). Default: the session "
                 "URL");
  app.add_option("--heartbeat-ms", options.heartbeat_period_ms, "Heartbeat period")
      ->capture_default_str()
      ->check(CLI::Range(10, 60000));
  app.add_option("--sleep-plan-ms", options.sleep_plan_ms,
                 "For benchmarking only (tools/bench-scaling.sh): every trajectory of a request "
                 "takes this many ms of wall time without using the CPU (planned for real, then "
                 "the worker sleeps for the rest); 0: off")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 600000.0));
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  return cred::RunService("cred-planner-worker", [&](cred::Transport& transport) {
    cred::CheckPlanUrlFlag(transport_flags, options.plan_url);
    const auto domain = cred::MakeDomain(cred::DomainConfigFromFlags(domain_flags));
    cred::PlannerWorker worker(transport, *domain, options);
    spdlog::info("cred-planner-worker '{}': planning {} on {}", options.worker_id, domain->name(),
                 transport.url());
    cred::WaitForTerminationSignal();
  }, transport_flags);
}
