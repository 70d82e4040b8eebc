// cred: the command-line front end. `cred run` runs a whole CRED session:
// in one process on LCM's memq:// provider (the default: every service of the
// pipeline in this process), or, with --transport udpm, as the designer of a
// multi-process session whose other services run as their own processes
// (deploy/launch.sh starts them all).

#include <signal.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "common/domain_fingerprint.h"
#include "common/heap_retention.h"
#include "common/parse_flags.h"
#include "common/planning_backend.h"
#include "common/session_rerun.h"
#include "common/session_store.h"
#include "common/study_plan.h"
#include "domains/registry.h"
#include "services/belief_sampler/belief_sampler_service.h"
#include "services/designer/designer.h"
#include "services/designer/remote_planning_backend.h"
#include "services/planner_worker/planner_worker.h"
#include "services/preference_collector/preference_collector.h"
#include "services/recorder/recorder.h"
#include "services/study/study_runner.h"
#include "services/wire/cli.h"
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
  double deadline_s = 60;
  double answer_timeout_s = 0;
  int retry_ms = 100;
  bool no_recorder = false;
  std::string resume;          // a session database to continue a session from
  std::string resume_session;  // which of its sessions (default: the newest unfinished)
  bool speculate = false;      // prepare the next query for both answers while one is awaited
  std::string plan_url;        // udpm: where plan results come (docs/pipeline.md, "Plan traffic")
  int think_ms = 0;            // a simulated user's time per answer (memq; udpm: the collector's)
  WebServer::Options web;      // --user web, in one process
  WebPage::Options page;
};

// SIGINT and SIGTERM end the session as interrupted (resumable) instead of
// killing the process: they are blocked in every thread and taken by one.
class TerminationWatch {
 public:
  TerminationWatch() {
    // A shell starts background jobs with SIGINT ignored; take it anyway.
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
  }
  // Calls on_signal(name) from a thread of its own when a signal comes.
  void Watch(std::function<void(const char*)> on_signal) {
    thread_ = std::thread([this, on_signal = std::move(on_signal)] {
      const timespec poll{0, 100 * 1000 * 1000};
      while (!stop_.load()) {
        const int sig = sigtimedwait(&set_, nullptr, &poll);
        if (sig == SIGINT || sig == SIGTERM) {
          signalled_ = sig;
          on_signal(sig == SIGINT ? "SIGINT" : "SIGTERM");
        }
      }
    });
  }
  // After Stop() no on_signal call runs or will run.
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  ~TerminationWatch() { Stop(); }
  int signalled() const { return signalled_.load(); }

 private:
  sigset_t set_;
  std::atomic<bool> stop_{false};
  std::atomic<int> signalled_{0};
  std::thread thread_;
};

// The session to resume from `db`: `session`, or the newest one not completed.
SessionRecord SessionToResume(const SessionStore& store, const std::string& session) {
  if (!session.empty()) {
    const auto s = store.LoadSession(session);
    CRED_CHECK_ARG(s.has_value(), "--resume: " << store.path() << " holds no session '" << session
                                                 << "' (cred-replay --db FILE --list lists them)");
    return *s;
  }
  const auto sessions = store.ListSessions();
  for (auto it = sessions.rbegin(); it != sessions.rend(); ++it) {
    if (it->status != SessionStatus::kCompleted && !it->placeholder) return *it;
  }
  CRED_CHECK_ARG(false, "--resume: " << store.path() << " holds no unfinished session");
  return {};
}

int Run(const RunFlags& flags, TerminationWatch* termination_watch) {
  if (flags.quiet) spdlog::set_level(spdlog::level::warn);
  const bool in_process = flags.transport_kind == "memq";
  const bool local_planner = flags.planner == "local";
  CRED_CHECK_ARG(in_process || !local_planner,
                 "--planner local plans in this process and needs --transport memq");
  CRED_CHECK_ARG(!flags.no_recorder || !in_process,
                 "--no-recorder is for --transport udpm (in one process the recorder is built in)");
  CRED_CHECK_ARG(flags.plan_url.empty() || !in_process,
                 "--plan-url is for --transport udpm (in one process plan traffic stays in it)");
  CheckPlanUrlFlag(flags.transport, flags.plan_url);
  CRED_CHECK_ARG(flags.resume_session.empty() || !flags.resume.empty(),
                 "--session names the session to resume and needs --resume");
  // Resuming: the session's own config, and its rounds so far, from the database.
  std::optional<SessionRecord> resumed;
  std::vector<Designer::RoundReport> resumed_rounds;
  std::string db = flags.db;
  if (!flags.resume.empty()) {
    CRED_CHECK_ARG(std::ifstream(flags.resume).good(),
                   "--resume: cannot read the session database " << flags.resume);
    const SessionStore store = SessionStore::Open(flags.resume);
    resumed = SessionToResume(store, flags.resume_session);
    if (resumed->status == SessionStatus::kCompleted) {
      // Nothing is left to do, e.g. a designer killed after the recorder had
      // acknowledged the end and restarted by deploy/launch.sh: not an error.
      std::printf("Session %s is already completed in %s (%lld of %d rounds stored); nothing "
                  "to resume\n",
                  resumed->id.c_str(), flags.resume.c_str(),
                  static_cast<long long>(store.CountRounds(resumed->id)), resumed->num_rounds);
      return 0;
    }
    resumed_rounds = Designer::ReportsFromStore(store.LoadRounds(resumed->id));
    for (size_t i = 0; i < resumed_rounds.size(); ++i) {
      CRED_CHECK_ARG(resumed_rounds[i].round == static_cast<int>(i) + 1,
                     "--resume: session '" << resumed->id << "' lacks round " << i + 1
                                          << " (it holds round " << resumed_rounds[i].round
                                          << "); it cannot be continued");
    }
    if (in_process) db = flags.resume;
  }
  const nlohmann::json domain_config =
      resumed ? SessionConfig::FromJson(nlohmann::json::parse(resumed->config_json)).domain
              : DomainConfigFromFlags(flags.domain);
  std::printf("Loading %s domain...\n", domain_config["name"].get<std::string>().c_str());
  std::fflush(stdout);
  const std::unique_ptr<Domain> domain = MakeDomain(domain_config);
  SessionConfig config =
      resumed ? SessionConfig::FromJson(nlohmann::json::parse(resumed->config_json))
              : SessionConfigFromFlags(flags.session, domain_config, *domain);
  const int workers = flags.workers > 0
                          ? flags.workers
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Stored in the config, so the session replays and re-runs with them.
  if (!resumed && flags.session.bo_batch == 0) {
    config.generator.bo_batch = BoBatchForWorkers(workers, config.generator);
  }
  if (!resumed && flags.session.bo_init == 0) {
    config.generator.bayesian_optimization.init_points =
        BoInitPointsForWorkers(workers, config.generator);
  }
  const std::string fingerprint = DomainFingerprint(*domain);
  const int deadline_ms = static_cast<int>(flags.deadline_s * 1000);
  const LcmTransport::Options transport_options =
      TransportOptionsFromFlags(flags.transport, in_process ? "memq://" : kDefaultUdpmUrl);
  const std::string& url = transport_options.url;
  CRED_CHECK_ARG(!in_process || url.rfind("memq://", 0) == 0,
                 "--transport memq runs every service in this process and needs a memq:// URL, "
                 "got " << url);
  LcmTransport transport(transport_options);

  // In one process every service of the pipeline lives here; over udpm only
  // the designer does and the launcher starts the rest.
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<BeliefSamplerService> sampler;
  std::unique_ptr<PreferenceCollector> collector;
  std::vector<std::unique_ptr<PlannerWorker>> planner_workers;
  if (in_process) {
    Recorder::Options recorder_options;
    recorder_options.db_path = db;
    recorder = std::make_unique<Recorder>(transport, recorder_options);
    sampler = std::make_unique<BeliefSamplerService>(transport, BeliefSamplerService::Options());
    PreferenceCollector::Options collector_options;
    if (config.user.kind == UserConfig::Kind::kTerminal) {
      collector_options.mode = PreferenceCollector::Options::Mode::kTerminal;
    } else if (config.user.kind == UserConfig::Kind::kWeb) {
      collector_options.mode = PreferenceCollector::Options::Mode::kWeb;
      collector_options.web = flags.web;
      collector_options.page = flags.page;
    }
    collector_options.think_ms = flags.think_ms;
    collector = std::make_unique<PreferenceCollector>(transport, collector_options);
    if (!collector->web_url().empty()) {
      std::printf("The participant answers at %s (open it in a browser)\n",
                  collector->web_url().c_str());
    }
    for (int i = 0; i < workers && !local_planner; ++i) {
      PlannerWorker::Options worker_options;
      worker_options.worker_id = "worker-" + std::to_string(i);
      worker_options.fingerprint = fingerprint;
      planner_workers.push_back(std::make_unique<PlannerWorker>(transport, *domain, worker_options));
    }
  }
  RemotePlanningBackend::Options backend_options;
  backend_options.domain = domain->name();
  backend_options.fingerprint = fingerprint;
  if (deadline_ms > 0) backend_options.no_worker_timeout_ms = deadline_ms;
  backend_options.plan_url = flags.plan_url;
  RemotePlanningBackend remote(transport, backend_options);
  LocalPlanningBackend::Options local_options;
  local_options.num_threads = workers;
  std::unique_ptr<LocalPlanningBackend> local;
  if (local_planner) local = std::make_unique<LocalPlanningBackend>(*domain, local_options);
  PlanningBackend& backend = local ? static_cast<PlanningBackend&>(*local) : remote;
  Designer::Options designer_options;
  designer_options.config = config;
  designer_options.fingerprint = fingerprint;
  designer_options.deadline_ms = deadline_ms;
  designer_options.answer_timeout_ms = static_cast<int>(flags.answer_timeout_s * 1000);
  designer_options.retry_ms = flags.retry_ms;
  designer_options.max_retry_ms = std::max(flags.retry_ms, 1000);
  designer_options.require_recorder = !flags.no_recorder;
  designer_options.resume = resumed_rounds;
  designer_options.summary_keeps_paths = false;  // the recorder has them
  designer_options.speculate = flags.speculate;
  Designer designer(transport, *domain, backend, designer_options, PrintRound);
  transport.Start();
  if (!resumed_rounds.empty()) {
    std::printf("Resuming session %s after round %zu of %d\n", config.session_id.c_str(),
                resumed_rounds.size(), config.rounds);
  }

  // How the round's environment is chosen: BO's batches only for the methods that design it.
  std::string environments;
  switch (EnvironmentStrategyOf(config.generator.method)) {
    case EnvironmentStrategy::kBayesianOptimization:
      environments = "BO " + std::to_string(config.generator.bayesian_optimization.init_points) +
                     " random then q = " + std::to_string(config.generator.bo_batch);
      break;
    case EnvironmentStrategy::kRandom:
      environments = std::to_string(config.generator.environment_evaluations) + " random environments";
      break;
    case EnvironmentStrategy::kFixed:
      environments = "the default environment";
      break;
  }
  std::printf("Session %s: %s on %s, %d rounds, %s, user %s%s, %s\n",
              config.session_id.c_str(), MethodName(config.generator.method).c_str(),
              domain->name().c_str(), config.rounds, environments.c_str(),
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
    const int wait_ms = deadline_ms > 0 ? deadline_ms : 30000;
    if (!remote.WaitForWorkers(std::max(1, flags.workers), wait_ms)) {
      std::string heard;
      for (const std::string& w : remote.MismatchedWorkers()) heard += "\n  " + w;
      std::fprintf(stderr,
                   "cred run: %zu of %d planner workers for %s (fingerprint %s) announced "
                   "themselves within %.0f s on %s%s%s\n",
                   remote.LiveWorkers().size(), std::max(1, flags.workers), domain->name().c_str(),
                   fingerprint.c_str(), wait_ms / 1000.0, url.c_str(),
                   heard.empty() ? "" : "; heard, but not usable:", heard.c_str());
      return 1;
    }
  }
  std::fflush(stdout);
  termination_watch->Watch([&designer](const char* name) {
    designer.Interrupt(std::string("interrupted by ") + name);
  });
  designer.Start();
  const Designer::Summary summary = designer.Wait(std::numeric_limits<int>::max());
  termination_watch->Stop();
  // The designer returns once the recorder acknowledged the end, so in one
  // process everything is committed; flush what the recorder still queues.
  if (recorder) recorder->Flush();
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
    // Where the planner's time went, from the workers' reports of how long
    // each request queued and planned (RemotePlanningBackend::Stats).
    const auto stats = remote.stats();
    const double n = static_cast<double>(summary.rounds.size());
    const auto share = [&](double ms) { return total_ms > 0 ? 100.0 * ms / total_ms : 0.0; };
    std::printf("Per round: %.1f ms waiting for planner workers = %.1f ms planning on the "
                "critical path per worker + %.1f ms queued at busy or unbalanced workers + %.1f ms messages "
                "in flight (queueing %.1f%%, messages %.1f%% of a round); %lld requests, %lld "
                "re-sent, %lld re-assigned, %lld duplicate results dropped\n",
                stats.wait_ms / n, stats.planning_ms / n, stats.queueing_ms / n,
                stats.messages_ms / n, share(stats.queueing_ms), share(stats.messages_ms),
                static_cast<long long>(stats.requests_sent), static_cast<long long>(stats.resent),
                static_cast<long long>(stats.reassigned),
                static_cast<long long>(stats.duplicates_dropped));
  }
  if (!summary.next_query_ms.empty()) {
    std::vector<double> ms = summary.next_query_ms;
    std::sort(ms.begin(), ms.end());
    std::printf("Next query after each answer: median %.1f ms, max %.1f ms (%zu rounds)", ms[ms.size() / 2],
                ms.back(), ms.size());
    if (designer_options.speculate) {
      const QuerySpeculation::Stats& sp = summary.speculation;
      std::printf("; speculation: %d rounds prepared, %d queries used, %d branches cancelled, %d missed",
                  sp.rounds, sp.used, sp.cancelled, sp.missed);
    }
    std::printf("\n");
  }
  if (transport.authenticated()) {
    const MessageAuthenticator::Stats auth = transport.authentication_stats();
    std::printf("Signed messages: %lld accepted; dropped %lld unsigned, %lld wrongly signed, %lld "
                "replayed\n",
                static_cast<long long>(auth.accepted), static_cast<long long>(auth.unsigned_messages),
                static_cast<long long>(auth.bad_mac), static_cast<long long>(auth.replayed));
  }
  if (in_process && (summary.completed || summary.interrupted)) {
    std::printf("Session %s to %s (session id %s)\n",
                summary.completed ? "written" : "interrupted; what was done is written",
                db.c_str(), config.session_id.c_str());
  }
  if (summary.interrupted) {
    std::fprintf(stderr, "cred run: %s; continue it with: cred run --resume %s --session %s\n",
                 summary.error.c_str(), in_process ? db.c_str() : "<the recorder's db>",
                 config.session_id.c_str());
    return 130;
  }
  if (!summary.completed) {
    std::fprintf(stderr, "cred run: %s\n", summary.error.c_str());
    return 1;
  }
  return 0;
}

struct RerunFlags {
  std::string db;
  std::string session;
  int workers = 0;
  double tolerance = 1e-9;
};

// `cred rerun`: every simulated-user session of the file (or one), recomputed
// and compared round by round. 0: all identical; 4: a divergence; an error
// (exit 2) when none could be compared.
int Rerun(const RerunFlags& flags) {
  spdlog::set_level(spdlog::level::warn);
  const SessionStore store = SessionStore::OpenReadOnly(flags.db);
  std::vector<SessionRecord> sessions;
  for (SessionRecord& s : store.ListSessions()) {
    if (flags.session.empty() || s.id == flags.session) sessions.push_back(std::move(s));
  }
  CRED_CHECK_ARG(!sessions.empty(), flags.db << (flags.session.empty() ? " holds no session"
                                                                        : " holds no session '" +
                                                                              flags.session + "'"));
  SessionRerun::Options options;
  options.tolerance = flags.tolerance;
  const SessionRerun rerun(options);
  int compared = 0, diverged = 0;
  for (const SessionRecord& session : sessions) {
    SessionConfig config;
    try {
      config = SessionRerun::ConfigOf(session);
    } catch (const InvalidArgument& e) {
      if (!flags.session.empty()) throw;
      std::printf("Session %s: skipped: %s\n", session.id.c_str(), e.what());
      continue;
    }
    const std::vector<RoundRecord> recorded = store.LoadRounds(session.id);
    if (recorded.empty()) {
      std::printf("Session %s: skipped: no stored round\n", session.id.c_str());
      continue;
    }
    std::printf("Session %s: %s on %s, seed %llu, %zu stored rounds (%s); recomputing...\n",
                session.id.c_str(), session.method.c_str(), session.domain.c_str(),
                static_cast<unsigned long long>(session.seed), recorded.size(),
                SessionStatusName(session.status).c_str());
    std::fflush(stdout);
    const std::unique_ptr<Domain> domain = MakeDomain(config.domain);
    LocalPlanningBackend::Options local_options;
    local_options.num_threads =
        flags.workers > 0 ? flags.workers
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    LocalPlanningBackend backend(*domain, local_options);
    const auto start = std::chrono::steady_clock::now();
    const SessionRerun::Summary summary =
        rerun.Run(*domain, backend, session, recorded, [](int round, bool same) {
          std::printf("  round %d %s\n", round, same ? "identical" : "DIVERGES");
          std::fflush(stdout);
        });
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++compared;
    if (!summary.not_stored.empty()) {
      std::string rounds;
      for (const int r : summary.not_stored) rounds += (rounds.empty() ? "" : ", ") + std::to_string(r);
      std::printf("  not stored, so not compared: rounds %s\n", rounds.c_str());
    }
    if (summary.divergence) {
      ++diverged;
      const RerunDivergence& d = *summary.divergence;
      std::printf("Session %s DIVERGES at round %d: %s recorded %s, recomputed %s (%.1f s)\n",
                  session.id.c_str(), d.round, d.field.c_str(), d.recorded.c_str(),
                  d.recomputed.c_str(), seconds);
    } else {
      std::printf("Session %s: %d rounds recomputed, identical to the recording (largest relative "
                  "difference %.3g, tolerance %.3g; %.1f s)\n",
                  session.id.c_str(), summary.rounds_compared, summary.max_deviation,
                  flags.tolerance, seconds);
    }
  }
  CRED_CHECK_ARG(compared > 0, flags.db << " holds no simulated-user session with stored rounds");
  std::printf("%d session%s recomputed: %d identical, %d diverging\n", compared,
              compared == 1 ? "" : "s", compared - diverged, diverged);
  return diverged > 0 ? 4 : 0;
}

struct StudyFlags {
  std::string plan;
  std::string db = "cred-study.db";
  std::string study_id;  // default: the plan file's name without .json
  int simulated = 0;
  int participants = 0;
  double beta_min = 1.0, beta_max = 10.0;
  std::string questionnaire = "rule";
  int workers = 0;
  double deadline_s = 60;
  double arrival_timeout_s = 3600;
  double step_timeout_s = 1800;
  bool quiet = false;
  WebServer::Options web;
};

// `cred study`: the whole study of a plan, resumable. 0: every participant
// asked for finished; 3: stopped early (resumable, the reason on stderr);
// 130: interrupted by a signal.
int Study(const StudyFlags& flags, TerminationWatch* termination_watch) {
  spdlog::set_level(flags.quiet ? spdlog::level::err : spdlog::level::warn);
  StudyPlan plan = StudyPlan::Load(flags.plan);
  StudyRunner::Options options;
  options.db_path = flags.db;
  options.study_id = flags.study_id;
  if (options.study_id.empty()) {
    options.study_id = std::filesystem::path(flags.plan).stem().string();
  }
  options.simulated = flags.simulated;
  options.participants = flags.participants;
  options.beta_min = flags.beta_min;
  options.beta_max = flags.beta_max;
  options.questionnaire_rule = flags.questionnaire;
  options.workers = flags.workers;
  options.deadline_ms = static_cast<int>(flags.deadline_s * 1000);
  options.arrival_timeout_ms = static_cast<int>(flags.arrival_timeout_s * 1000);
  options.step_timeout_ms = static_cast<int>(flags.step_timeout_s * 1000);
  options.web = flags.web;
  options.progress = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  std::printf("Study '%s' (%s): %zu tasks, %zu conditions, %d queries per condition, %d planned "
              "participants; writing to %s\n",
              options.study_id.c_str(), plan.name.c_str(), plan.tasks.size(), plan.conditions.size(),
              plan.queries_per_condition, plan.participants, flags.db.c_str());
  std::fflush(stdout);
  StudyRunner runner(plan, options);
  if (!runner.url().empty()) {
    std::printf("Participants answer at %s (open it in a browser)\n", runner.url().c_str());
    std::fflush(stdout);
  }
  termination_watch->Watch([&runner](const char* name) {
    runner.Interrupt(std::string("interrupted by ") + name);
  });
  const auto start = std::chrono::steady_clock::now();
  const StudyRunner::Summary summary = runner.Run();
  termination_watch->Stop();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("\n%d participants finished in this run (%d of them resumed), %d sessions run (%d "
              "resumed), %.1f s; %d of %d planned participants have completed study '%s' in %s\n",
              summary.participants_completed, summary.participants_resumed, summary.sessions_run,
              summary.sessions_resumed, seconds, summary.study_participants_completed,
              plan.participants, options.study_id.c_str(), flags.db.c_str());
  if (summary.interrupted) {
    std::fprintf(stderr,
                 "cred study: stopped: %s; run the same command again to resume where it "
                 "stopped\n",
                 summary.stopped.c_str());
    return termination_watch->signalled() ? 130 : 3;
  }
  return 0;
}

}  // namespace
}  // namespace cred

int main(int argc, char** argv) {
  // A round's large buffers are not faulted in again the next round.
  cred::RetainFreedMemory();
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
  cred::AddWebCollectorFlags(*run_cmd, &run.web, &run.page);
  cred::AddTransportFlags(*run_cmd, &run.transport,
                          std::string("default memq:// or ") + cred::kDefaultUdpmUrl);
  run_cmd->add_option("--plan-url", run.plan_url,
                      "udpm only: a udpm:// URL (a port of the designer's own) to hear "
                      "PLAN_RESULTs on, named in every PLAN_REQUEST; requests go to each worker's "
                      "own --plan-url. Plan traffic then wakes only the processes it is for, "
                      "and is not seen on --lcm-url (docs/pipeline.md, \"Plan traffic\"). "
                      "Default: the session URL");
  run_cmd->add_option("--workers", run.workers,
                      "memq: planner workers started in this process (default: one per core); "
                      "udpm: workers to wait for before starting (default 1). Either way the "
                      "default --bo-batch is chosen for this many (default: one per core)")
      ->check(CLI::Range(1, 256));
  run_cmd->add_option("--planner", run.planner,
                      "memq only: 'workers' plans on planner-worker services over LCM; 'local' "
                      "plans on threads of the designer, with no plan messages (the baseline of "
                      "tools/bench-pipeline.sh)")
      ->capture_default_str()
      ->check(CLI::IsMember({"workers", "local"}));
  run_cmd->add_flag("--quiet", run.quiet, "Only warnings and errors from the services");
  run_cmd->add_option("--deadline-s", run.deadline_s,
                      "End the session as aborted, with the reason, when a service it needs "
                      "(belief sampler, recorder, planner workers, a silent preference collector) "
                      "makes no progress for this long; it is named after 3 s. 0: never for the sampler, "
                      "recorder and collector, while plans still fail after 10 s without a live "
                      "planner worker (over udpm: 30 s for the first to announce itself)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 86400.0));
  run_cmd->add_option("--answer-timeout-s", run.answer_timeout_s,
                      "End the session as aborted when a query stays unanswered this long, even "
                      "while the collector is alive. 0: no limit")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 86400.0));
  run_cmd->add_option("--retry-ms", run.retry_ms,
                      "First re-send of a message that was not answered (doubling up to 1 s, "
                      "or to this when longer; at most 5 s, so services bound to the session "
                      "hear it re-announced within their 15 s)")
      ->capture_default_str()
      ->check(CLI::Range(10, 5000));
  run_cmd->add_flag("--speculate", run.speculate,
                    "While a query waits for its answer, prepare the next query for both answers "
                    "(their beliefs and plans; the likelier first), so it goes out as soon as the "
                    "belief after the real answer arrives. The query is exactly the one it would "
                    "be without; the other answer's work is cancelled at its next planning step");
  run_cmd->add_option("--user-think-ms", run.think_ms,
                      "A simulated user waits this long before each answer, as a person thinks "
                      "(memq: here; udpm: deploy/launch.sh gives it to the preference collector)")
      ->capture_default_str()
      ->check(CLI::Range(0, 3600000));
  run_cmd->add_flag("--no-recorder", run.no_recorder,
                    "udpm only: run without a cred-recorder acknowledging the rounds (nothing "
                    "is stored). Without it a session no recorder acknowledges does not start");
  run_cmd->add_option("--resume", run.resume,
                      "Continue an interrupted or aborted session from this session database at "
                      "its next round, with its own settings (session and domain flags are not "
                      "used); in one process the session goes on being written to it. A "
                      "completed session is left as it is (exit status 0)")
      ->check(CLI::ExistingFile);
  run_cmd->add_option("--session", run.resume_session,
                      "With --resume: the session to continue (default: the newest unfinished)");
  cred::RerunFlags rerun;
  CLI::App* rerun_cmd = app.add_subcommand(
      "rerun",
      "Recompute every round of the recorded simulated-user sessions of a database from their "
      "stored config and seed with this version's code, and compare with what was recorded: θ, "
      "features, answer, information gain, belief mean, accuracies, distinct candidates, "
      "environments evaluated. Prints the first divergence. Exit status 0 when every session "
      "is identical, 4 on a divergence, 2 on an error (nothing to compare). Sessions answered by "
      "a person are skipped. The database is opened read-only");
  rerun_cmd->add_option("--db", rerun.db, "Session database (cred run, cred-recorder, cred-log import)")
      ->required();
  rerun_cmd->add_option("--session", rerun.session, "Only this session (default: every session)");
  rerun_cmd->add_option("--workers", rerun.workers, "Planning threads (default: one per core)")
      ->check(CLI::Range(1, 256));
  rerun_cmd->add_option("--tolerance", rerun.tolerance,
                        "Difference allowed between a recorded double a and its recomputed b: "
                        "|a - b| / max(1, |a|), so relative above 1 and absolute below")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cred::StudyFlags study;
  CLI::App* study_cmd = app.add_subcommand(
      "study",
      "Run a user study from its plan (docs/study.md): each participant gives consent, then does "
      "every task and condition in a counterbalanced order (the queries of a session, then the "
      "questionnaires), and an end page. Participants are people at the web page, or simulated "
      "(--simulated N). Every step is stored in the session database as it is done; run the same "
      "command again to resume a stopped study at the participant and step where it stopped. "
      "Exit status 0 when done, 3 when stopped early (resumable), 130 on SIGINT/SIGTERM, 2 on "
      "an error");
  study_cmd->add_option("--plan", study.plan, "The study plan (JSON; deploy/studies/cred-paper.json "
                                              "is the paper's design)")
      ->required()
      ->check(CLI::ExistingFile);
  study_cmd->add_option("--db", study.db, "Session database the study and its sessions are written to")
      ->capture_default_str();
  study_cmd->add_option("--study-id", study.study_id,
                        "The study's id in the database (default: the plan file's name without "
                        ".json)");
  study_cmd->add_option("--simulated", study.simulated,
                        "Run N simulated participants (S01, S02, ...: Boltzmann-rational users with "
                        "the instructed w) instead of people at the page")
      ->check(CLI::Range(1, 10000));
  study_cmd->add_option("--participants", study.participants,
                        "People: take this many participants through the study, then stop "
                        "(default: until the plan's number have completed)")
      ->check(CLI::Range(1, 10000));
  study_cmd->add_option("--beta-min", study.beta_min,
                        "Simulated participants: the smallest β (drawn log-uniformly per "
                        "participant in [min, max] from the plan's seed)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1e3));
  study_cmd->add_option("--beta-max", study.beta_max, "Simulated participants: the largest β")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1e3));
  study_cmd->add_option("--questionnaire", study.questionnaire,
                        "Simulated participants' questionnaires: 'rule' answers them by the rule "
                        "of docs/study.md, 'empty' leaves them unanswered")
      ->capture_default_str()
      ->check(CLI::IsMember({"rule", "empty"}));
  study_cmd->add_option("--web-port", study.web.port,
                        "People: the port of the participants' page (0: any free port); the page "
                        "never shows the condition's method or the feature values")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  study_cmd->add_option("--web-listen", study.web.listen,
                        "People: the address the page listens on; the default serves this host "
                        "only, 0.0.0.0 opens it to every network this host is on")
      ->capture_default_str();
  study_cmd->add_option("--workers", study.workers,
                        "Planner workers of each session (default: one per core); Bayesian "
                        "optimisation's batch and random environments are chosen for them unless "
                        "the plan sets bo_batch and bo_init_points")
      ->check(CLI::Range(1, 256));
  study_cmd->add_option("--deadline-s", study.deadline_s,
                        "A session's services must make progress within this long (as cred run's)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 86400.0));
  study_cmd->add_option("--arrival-timeout-s", study.arrival_timeout_s,
                        "People: stop (resumably) when no participant arrives at the page this long")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 864000.0));
  study_cmd->add_option("--step-timeout-s", study.step_timeout_s,
                        "People: stop (resumably) when a query, instructions or questionnaire stays "
                        "unanswered this long")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 86400.0));
  study_cmd->add_flag("--quiet", study.quiet, "Only errors from the services");
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  try {
    cred::TerminationWatch termination_watch;  // before any thread starts
    if (*run_cmd) return cred::Run(run, &termination_watch);
    if (*rerun_cmd) return cred::Rerun(rerun);
    if (*study_cmd) return cred::Study(study, &termination_watch);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
