// cred-experiment: the paper's comparison, run in-process. One session per
// method × simulated user × seed (common/session_runner.h: the same round as
// the pipeline), sessions in parallel over the machine's cores, every round
// stored in a SQLite results file with the recorder's schema, and a CSV of
// accuracy per method, user and round. A re-run with the same flags skips the
// sessions the results file already holds as completed.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "common/check.h"
#include "common/heap_retention.h"
#include "common/parse_flags.h"
#include "common/planning_backend.h"
#include "common/session_runner.h"
#include "common/session_store.h"
#include "domains/registry.h"
#include "services/wire/cli.h"

namespace cred {
namespace {

struct ExperimentFlags {
  DomainFlags domain;
  std::vector<std::string> methods;  // empty: all eight
  int users = 10;
  int rounds = 20;
  std::vector<uint64_t> seeds = {0};
  double user_beta = 0.0;
  int samples = 0, diverse = 0, evaluations = 0, bo_batch = 1, bo_init = 5;
  double beta = 0.0;
  int jobs = 0;
  std::string db = "cred-experiment.db";
  std::string csv;  // empty: the db path with .csv
  bool progress = true;
};

struct Planned {
  SessionConfig config;
  std::string method, user;
};

int64_t NowUtime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string FormatDuration(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, s / 60 % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  }
  return buf;
}

// One line on stderr, redrawn in place: rounds done of all rounds to run,
// sessions, elapsed time and the ETA at the rate of this run so far.
class Progress {
 public:
  Progress(int sessions, int rounds_per_session, bool enabled)
      : sessions_(sessions),
        total_(sessions * rounds_per_session),
        enabled_(enabled),
        tty_(isatty(fileno(stderr))),
        start_(std::chrono::steady_clock::now()) {}

  void Round() { Update(1, 0); }
  void Session() { Update(0, 1); }
  void Done() {
    if (enabled_) std::fprintf(stderr, "\n");
  }

 private:
  void Update(int rounds, int sessions) {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ += rounds;
    sessions_done_ += sessions;
    if (!enabled_) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    // Without a terminal, print a line per tenth of the work instead of redrawing.
    const int tenth = total_ > 0 ? 10 * done_ / total_ : 10;
    if (!tty_ && rounds > 0 && tenth == last_tenth_) return;
    last_tenth_ = tenth;
    constexpr int kWidth = 30;
    const int filled = total_ > 0 ? kWidth * done_ / total_ : kWidth;
    const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '-');
    const std::string eta =
        done_ > 0 ? FormatDuration(elapsed * (total_ - done_) / done_) : std::string("?");
    std::fprintf(stderr, "%s[%s] %d/%d rounds, %d/%d sessions, %s elapsed, ETA %s%s",
                 tty_ ? "\r" : "", bar.c_str(), done_, total_, sessions_done_, sessions_,
                 FormatDuration(elapsed).c_str(), eta.c_str(), tty_ ? "   " : "\n");
    std::fflush(stderr);
  }

  const int sessions_, total_;
  const bool enabled_, tty_;
  const std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  int done_ = 0, sessions_done_ = 0, last_tenth_ = -1;
};

std::vector<Planned> Plan(const ExperimentFlags& flags, const nlohmann::json& domain_config,
                          const Domain& domain) {
  std::vector<Method> methods;
  if (flags.methods.empty()) {
    methods = AllMethods();
  } else {
    for (const std::string& m : flags.methods) methods.push_back(ParseMethod(m));
  }
  std::vector<Planned> plan;
  for (uint64_t seed : flags.seeds) {
    for (Method method : methods) {
      for (int u = 0; u < flags.users; ++u) {
        SessionFlags s;
        s.method = MethodName(method);
        s.rounds = flags.rounds;
        s.seed = seed;
        s.user = "kmeans:" + std::to_string(u);
        s.user_beta = flags.user_beta;
        s.samples = flags.samples;
        s.diverse = flags.diverse;
        s.evaluations = flags.evaluations;
        s.bo_batch = flags.bo_batch;
        s.bo_init = flags.bo_init;
        s.beta = flags.beta;
        // No timestamp: the id names the session across runs, for resuming.
        s.session_id = domain.name() + "-" + s.method + "-kmeans" + std::to_string(u) + "-s" +
                       std::to_string(seed);
        plan.push_back({SessionConfigFromFlags(s, domain_config, domain), s.method, s.user});
      }
    }
  }
  return plan;
}

// Whether the results file holds the session completed. A stored session of
// the same id with another configuration (other flags into the same file)
// is an error: skipping it would report results of other settings.
bool Finished(const SessionStore& store, const SessionConfig& config) {
  const auto s = store.LoadSession(config.session_id);
  if (!s || s->placeholder) return false;
  CRED_CHECK_ARG(s->config_json == config.ToJson().dump(),
                 store.path() << " holds session " << config.session_id
                              << " with another configuration; use another --db for other "
                                 "settings");
  return s->status == SessionStatus::kCompleted && s->rounds_completed == config.rounds;
}

// Runs one session and stores it. Rounds an interrupted run already stored
// are recomputed (the session is deterministic) and must agree with what is
// stored; only the missing ones are committed.
void RunSession(const Domain& domain, SessionStore& store, const SessionConfig& config,
                Progress& progress) {
  LocalPlanningBackend::Options backend_options;
  backend_options.num_threads = 1;  // the parallelism is across sessions
  LocalPlanningBackend backend(domain, backend_options);
  SessionRunner runner(domain, backend, config);
  store.UpsertSession(runner.Record(NowUtime()));
  const auto last = store.LastRound(config.session_id);
  const int stored = last ? last->round : 0;
  runner.Run([&](const RoundRecord& r) {
    if (r.round <= stored) {
      const auto old = store.LoadRound(config.session_id, r.round);
      if (!old || old->a.features != r.a.features || old->b.features != r.b.features ||
          old->answer != r.answer) {
        throw StoreConflict("session " + config.session_id + " round " +
                            std::to_string(r.round) +
                            ": the stored round differs from the recomputed one");
      }
    } else {
      store.CommitRound(r, {});
    }
    progress.Round();
  });
  store.FinishSession(config.session_id, SessionStatus::kCompleted, NowUtime(), config.rounds,
                      "");
}

void WriteCsv(const std::string& path, const SessionStore& store,
              const std::vector<Planned>& plan) {
  std::ofstream out(path);
  CRED_CHECK_ARG(out, "cannot write the CSV file " << path);
  out << "session_id,method,user,seed,round,accuracy,info_gain,generation_ms,wall_ms,"
         "environments_evaluated,trajectory_accuracy,distinct_candidates,equal_features\n";
  out.precision(10);
  for (const Planned& p : plan) {
    for (const RoundRecord& r : store.LoadRounds(p.config.session_id)) {
      out << r.session_id << ',' << p.method << ',' << p.user << ',' << p.config.seed << ','
          << r.round << ',' << r.accuracy.value_or(0.0) << ',' << r.info_gain << ','
          << r.generation_ms << ',' << r.wall_ms << ',' << r.environments_evaluated << ','
          << r.trajectory_accuracy.value_or(0.0) << ',' << r.distinct_candidates.value_or(0)
          << ',' << (r.a.features == r.b.features ? 1 : 0) << '\n';
    }
  }
  CRED_CHECK_ARG(out.good(), "writing " << path << " failed");
}

int Run(const ExperimentFlags& flags) {
  spdlog::set_level(spdlog::level::warn);
  CRED_CHECK_ARG(flags.users >= 1 && flags.users <= 10,
                 "--users must be in 1..10 (the K-means ground truths), got " << flags.users);
  const nlohmann::json domain_config = DomainConfigFromFlags(flags.domain);
  const std::unique_ptr<const Domain> domain = MakeDomain(domain_config);
  const std::vector<Planned> plan = Plan(flags, domain_config, *domain);
  SessionStore store = SessionStore::Open(flags.db);

  std::vector<const SessionConfig*> todo;
  for (const Planned& p : plan) {
    if (!Finished(store, p.config)) todo.push_back(&p.config);
  }
  const int jobs = std::max(1, std::min<int>(static_cast<int>(todo.size()),
                                             flags.jobs > 0 ? flags.jobs
                                                            : std::thread::hardware_concurrency()));
  std::fprintf(stderr, "cred-experiment: %zu sessions (%zu already completed in %s), %d to run "
               "on %d threads\n",
               plan.size(), plan.size() - todo.size(), flags.db.c_str(), static_cast<int>(todo.size()),
               jobs);
  Progress progress(static_cast<int>(todo.size()), flags.rounds, flags.progress);
  std::atomic<size_t> next{0};
  std::mutex errors_mutex;
  std::vector<std::string> errors;
  auto worker = [&] {
    for (size_t i; (i = next++) < todo.size();) {
      const SessionConfig& config = *todo[i];
      try {
        RunSession(*domain, store, config, progress);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(errors_mutex);
        errors.push_back(config.session_id + ": " + e.what());
        try {
          const auto last = store.LastRound(config.session_id);
          store.FinishSession(config.session_id, SessionStatus::kAborted, NowUtime(),
                              last ? last->round : 0, e.what());
        } catch (const std::exception&) {
          // The session row itself could not be written; the error above says why.
        }
      }
      progress.Session();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs && !todo.empty(); ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  progress.Done();

  const std::string csv = !flags.csv.empty()
                              ? flags.csv
                              : std::filesystem::path(flags.db).replace_extension(".csv").string();
  WriteCsv(csv, store, plan);
  std::fprintf(stderr, "cred-experiment: results in %s, accuracy per round in %s\n",
               flags.db.c_str(), csv.c_str());
  for (const std::string& e : errors) std::fprintf(stderr, "cred-experiment: failed: %s\n", e.c_str());
  return errors.empty() ? 0 : 1;
}

}  // namespace
}  // namespace cred

int main(int argc, char** argv) {
  // Its planning threads build a simulator world per rollout, as a worker does.
  cred::RetainFreedMemory();
  CLI::App app{"cred-experiment: run every method of the paper against the K-means ground-truth "
               "users (one session per method x user x seed, in parallel), store every round in "
               "a SQLite results file (the recorder's schema) and the accuracy per round in a "
               "CSV. Re-running with the same flags resumes: completed sessions are skipped."};
  cred::ExperimentFlags f;
  cred::AddDomainFlags(app, &f.domain);
  app.add_option("--methods", f.methods,
                 "Methods, comma-separated (default: all eight: " + cred::MethodNames() + ")")
      ->delimiter(',')
      ->check(cred::MethodNameValidator());
  app.add_option("--users", f.users, "Simulated users: the first N of the 10 K-means ground truths")
      ->capture_default_str()
      ->check(CLI::Range(1, 10));
  app.add_option("--rounds", f.rounds, "Rounds per session")->capture_default_str()->check(
      CLI::Range(1, 10000));
  app.add_option("--seeds", f.seeds, "Session seeds, comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--user-beta", f.user_beta,
                 "Simulated users' rationality β: 0 answers noiselessly, β > 0 Boltzmann")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--samples", f.samples, "Belief samples S (default 1000)")->check(
      CLI::Range(2, 20000));
  app.add_option("--diverse", f.diverse, "Diverse weights M per environment (default 10)")
      ->check(CLI::Range(2, 512));
  app.add_option("--evaluations", f.evaluations,
                 "Environments evaluated per round by BO / randomisation (default 30)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--bo-batch", f.bo_batch,
                 "Environments BO proposes and plans together per step (kriging believer; 1: the "
                 "paper's sequential BO)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--bo-init", f.bo_init,
                 "Random environments BO evaluates first, before the GP guides")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--beta", f.beta,
                 "Likelihood β of the belief and the information gain (default: the domain's, " +
                     std::string(cred::kLikelihoodBetaDefaults) + ")")
      ->check(CLI::PositiveNumber);
  app.add_option("--jobs", f.jobs, "Sessions run at once (default: one per core)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--db", f.db, "SQLite results file (created, or resumed when it exists)")
      ->capture_default_str();
  app.add_option("--csv", f.csv, "CSV of accuracy per method, user and round (default: the "
                                 "results file with .csv)");
  bool no_progress = false;
  app.add_flag("--no-progress", no_progress, "No progress bar on stderr");
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;
  f.progress = !no_progress;
  try {
    return cred::Run(f);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred-experiment: error: %s\n", e.what());
    return 2;
  }
}
