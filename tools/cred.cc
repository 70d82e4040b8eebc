// cred: the command-line front end. `cred run` runs a whole CRED session:
// in one process on LCM's memq:// provider (the default: every service of the
// pipeline in this process), or, with --transport udpm, as the designer of a
// multi-process session whose other services run as their own processes
// (deploy/launch.sh starts them all).

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>
#include <vector>

#include "common/planning_backend.h"
#include "domains/registry.h"
#include "services/belief_sampler/belief_sampler_service.h"
#include "services/wire/cli.h"
#include "services/designer/designer.h"
#include "services/planner_worker/planner_worker.h"
#include "services/preference_collector/preference_collector.h"
#include "services/recorder/recorder.h"
#include "services/designer/remote_planning_backend.h"
#include "services/wire/transport.h"

namespace cred {
namespace {

std::string FormatVector(const Eigen::VectorXd& v, int precision = 2) {
  std::string out = "[";
  char buf[32];
  for (int i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.*f", i ? " " : "", precision, v[i]);
    out += buf;
  }
  return out + "]";
}

void PrintRound(const Designer::RoundReport& r) {
  const std::string accuracy =
      r.accuracy ? fmt::format("{:+.3f}", *r.accuracy) : std::string("   n/a");
  std::printf("round %3d  theta %s  info gain %.3f bits  answer %s  accuracy %s  %7.0f ms\n",
              r.round, FormatVector(r.query.theta).c_str(), r.query.info_gain,
              r.answer > 0 ? "A" : "B", accuracy.c_str(), r.wall_ms);
  std::fflush(stdout);
}

struct RunFlags {
  DomainFlags domain;
  SessionFlags session;
  TransportFlags transport;
  std::string transport_kind = "memq";
  std::string db = "cred-session.db";
  int workers = 0;
  std::string planner = "workers";
  bool quiet = false;
};

int Run(const RunFlags& flags) {
  if (flags.quiet) spdlog::set_level(spdlog::level::warn);
  const bool in_process = flags.transport_kind == "memq";
  const bool local_planner = flags.planner == "local";
  CRED_CHECK_ARG(in_process || !local_planner,
                 "--planner local plans in this process and needs --transport memq");
  const nlohmann::json domain_config = DomainConfigFromFlags(flags.domain);
  std::printf("Loading %s domain...\n", domain_config["name"].get<std::string>().c_str());
  std::fflush(stdout);
  const std::unique_ptr<Domain> domain = MakeDomain(domain_config);
  const SessionConfig config = SessionConfigFromFlags(flags.session, domain_config, *domain);
  const std::string url =
      !flags.transport.url.empty() ? flags.transport.url : (in_process ? "memq://" : kDefaultUdpmUrl);
  CRED_CHECK_ARG(!in_process || url.rfind("memq://", 0) == 0,
                 "--transport memq runs every service in this process and needs a memq:// URL, "
                 "got " << url);
  LcmTransport transport(url);

  const int workers = flags.workers > 0
                          ? flags.workers
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // In one process every service of the pipeline lives here; over udpm only
  // the designer does and the launcher starts the rest.
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<BeliefSamplerService> sampler;
  std::unique_ptr<PreferenceCollector> collector;
  std::vector<std::unique_ptr<PlannerWorker>> planner_workers;
  if (in_process) {
    Recorder::Options recorder_options;
    recorder_options.db_path = flags.db;
    recorder = std::make_unique<Recorder>(transport, recorder_options);
    sampler = std::make_unique<BeliefSamplerService>(transport, BeliefSamplerService::Options());
    PreferenceCollector::Options collector_options;
    if (config.user.kind == UserConfig::Kind::kTerminal) {
      collector_options.mode = PreferenceCollector::Options::Mode::kTerminal;
    }
    collector = std::make_unique<PreferenceCollector>(transport, collector_options);
    for (int i = 0; i < workers && !local_planner; ++i) {
      PlannerWorker::Options worker_options;
      worker_options.worker_id = "worker-" + std::to_string(i);
      planner_workers.push_back(std::make_unique<PlannerWorker>(transport, *domain, worker_options));
    }
  }
  RemotePlanningBackend::Options backend_options;
  backend_options.domain = domain->name();
  RemotePlanningBackend remote(transport, backend_options);
  LocalPlanningBackend::Options local_options;
  local_options.num_threads = workers;
  std::unique_ptr<LocalPlanningBackend> local;
  if (local_planner) local = std::make_unique<LocalPlanningBackend>(*domain, local_options);
  PlanningBackend& backend = local ? static_cast<PlanningBackend&>(*local) : remote;
  Designer::Options designer_options;
  designer_options.config = config;
  Designer designer(transport, *domain, backend, designer_options, PrintRound);
  transport.Start();

  std::printf("Session %s: %s on %s, %d rounds, user %s%s, %s\n", config.session_id.c_str(),
              MethodName(config.generator.method).c_str(), domain->name().c_str(), config.rounds,
              config.user.preset.c_str(),
              config.user.w.size() ? (" w = " + FormatVector(config.user.w)).c_str() : "",
              !in_process     ? ("over " + url).c_str()
              : local_planner ? ("in one process, planning on " + std::to_string(workers) +
                                 " local threads").c_str()
                              : ("in one process, " + std::to_string(workers) +
                                 " planner workers").c_str());
  if (!in_process) {
    std::printf("Waiting for planner workers...\n");
    std::fflush(stdout);
    if (!remote.WaitForWorkers(std::max(1, flags.workers), 30000)) {
      std::fprintf(stderr, "cred run: no planner worker announced itself within 30 s on %s\n",
                   url.c_str());
      return 1;
    }
  }
  std::fflush(stdout);
  designer.Start();
  const Designer::Summary summary = designer.Wait(24 * 3600 * 1000);
  // The last ROUND and the SESSION_END may still be queued in LCM (bounded,
  // so a recorder that failed cannot hang the exit).
  if (recorder) recorder->WaitForCommits(1, static_cast<int64_t>(summary.rounds.size()), 10000);
  transport.Stop();

  double total_ms = 0;
  for (const auto& r : summary.rounds) total_ms += r.wall_ms;
  std::printf("\n%s after %zu rounds: ", summary.completed ? "Done" : "Stopped",
              summary.rounds.size());
  if (!summary.rounds.empty()) {
    const auto& last = summary.rounds.back();
    std::printf("belief mean %s", FormatVector(last.belief_mean, 3).c_str());
    if (last.accuracy) std::printf(", accuracy %.3f", *last.accuracy);
    std::printf(", %.1f s in all (%.0f ms per round)", total_ms / 1000.0,
                total_ms / summary.rounds.size());
  }
  std::printf("\n");
  if (!local && !summary.rounds.empty()) {
    // Where the planner's time went: workers planning vs. messages in flight.
    const auto stats = remote.stats();
    const double n = static_cast<double>(summary.rounds.size());
    const double messaging = std::max(0.0, stats.wait_ms - stats.planning_ms);
    std::printf("Per round: %.1f ms waiting for planner workers = %.1f ms planning + %.1f ms "
                "messaging (%.1f%% of a round); %lld requests, %lld re-assigned, %lld duplicate "
                "results dropped\n",
                stats.wait_ms / n, stats.planning_ms / n, messaging / n,
                total_ms > 0 ? 100.0 * messaging / total_ms : 0.0,
                static_cast<long long>(stats.requests_sent), static_cast<long long>(stats.reassigned),
                static_cast<long long>(stats.duplicates_dropped));
  }
  if (in_process) std::printf("Session written to %s (session id %s)\n", flags.db.c_str(),
                              config.session_id.c_str());
  if (!summary.completed) {
    std::fprintf(stderr, "cred run: %s\n", summary.error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace
}  // namespace cred

int main(int argc, char** argv) {
  CLI::App app{"cred: Counterfactual Reasoning and Environment Design for active preference "
               "learning, as a pipeline of LCM services"};
  app.require_subcommand(1);
  cred::RunFlags run;
  CLI::App* run_cmd = app.add_subcommand(
      "run",
      "Run a whole CRED session: choose environments by Bayesian optimisation, query "
      "counterfactual trajectory pairs, learn the user's reward from the answers. One progress "
      "line per round; the session is written to a SQLite file.");
  cred::AddDomainFlags(*run_cmd, &run.domain);
  cred::AddSessionFlags(*run_cmd, &run.session);
  run_cmd->add_option("--db", run.db, "SQLite file the session is written to (memq only; over "
                                      "udpm the cred-recorder process writes it)")
      ->capture_default_str();
  run_cmd->add_option("--transport", run.transport_kind,
                      "memq: every service in this process; udpm: this process is the designer "
                      "and the other services run as processes (see deploy/launch.sh)")
      ->capture_default_str()
      ->check(CLI::IsMember({"memq", "udpm"}));
  cred::AddTransportFlags(*run_cmd, &run.transport,
                          std::string("default memq:// or ") + cred::kDefaultUdpmUrl);
  run_cmd->add_option("--workers", run.workers,
                      "memq: planner workers started in this process (default: one per core); "
                      "udpm: workers to wait for before starting")
      ->check(CLI::Range(1, 256));
  run_cmd->add_option("--planner", run.planner,
                      "memq only: 'workers' plans on planner-worker services over LCM; 'local' "
                      "plans on threads of the designer, with no plan messages (the baseline of "
                      "tools/bench-pipeline.sh)")
      ->capture_default_str()
      ->check(CLI::IsMember({"workers", "local"}));
  run_cmd->add_flag("--quiet", run.quiet, "Only warnings and errors from the services");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*run_cmd) return cred::Run(run);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
