// The experiment tool end to end: the in-process session runner agrees with
// the pipeline round for round, every method produces valid queries on the
// real navigation map, and a short experiment (2 users × 3 methods × 4
// rounds) produces the CSV, the figures and the table, and resumes without
// redoing finished sessions. Runs the built cred-experiment and cred-report.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include "common/planning_backend.h"
#include "common/session_runner.h"
#include "common/session_store.h"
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

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "cred-experiment-test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs a tool of this build; returns its exit status, stderr in *err.
int RunTool(const std::string& tool, const std::string& args, const fs::path& dir,
            std::string* err) {
  const fs::path exe = fs::path(CRED_BINARY_DIR) / "tools" / tool;
  EXPECT_TRUE(fs::exists(exe)) << exe << " is missing: build the " << tool << " target";
  const fs::path err_file = dir / (tool + ".stderr");
  const std::string command = "'" + exe.string() + "' " + args + " > '" +
                              (dir / (tool + ".stdout")).string() + "' 2> '" +
                              err_file.string() + "'";
  const int status = std::system(command.c_str());
  *err = ReadText(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

SessionConfig Config(const Domain& domain, const std::string& method, const std::string& user,
                     int rounds, uint64_t seed) {
  SessionFlags flags;
  flags.method = method;
  flags.user = user;
  flags.rounds = rounds;
  flags.seed = seed;
  flags.session_id = "experiment-" + method;
  return SessionConfigFromFlags(flags, {{"name", "navigation"}}, domain);
}

// The pipeline (every service on memq://, planning on planner workers) and the
// session runner make the same session from the same config.
TEST(ExperimentTest, SessionRunnerAgreesWithThePipeline) {
  const fs::path dir = TempDir("agreement");
  const std::unique_ptr<Domain> domain = MakeDomain({{"name", "navigation"}});
  for (const std::string method : {"CRED", "RR", "MBP"}) {
    const SessionConfig config = Config(*domain, method, "kmeans:4", 3, 11);
    std::vector<Designer::RoundReport> pipeline;
    {
      LcmTransport transport("memq://");
      Recorder::Options recorder_options;
      recorder_options.db_path = (dir / (method + ".db")).string();
      Recorder recorder(transport, recorder_options);
      BeliefSamplerService sampler(transport, BeliefSamplerService::Options());
      PreferenceCollector collector(transport, PreferenceCollector::Options());
      std::vector<std::unique_ptr<PlannerWorker>> workers;
      for (int i = 0; i < 2; ++i) {
        PlannerWorker::Options o;
        o.worker_id = "worker-" + std::to_string(i);
        workers.push_back(std::make_unique<PlannerWorker>(transport, *domain, o));
      }
      RemotePlanningBackend::Options b;
      b.domain = domain->name();
      RemotePlanningBackend backend(transport, b);
      transport.Start();
      Designer::Options options;
      options.config = config;
      Designer designer(transport, *domain, backend, options);
      designer.Start();
      const Designer::Summary summary = designer.Wait(300000);
      transport.Stop();
      ASSERT_TRUE(summary.completed) << summary.error;
      pipeline = summary.rounds;
    }
    LocalPlanningBackend backend(*domain, LocalPlanningBackend::Options{1});
    const std::vector<RoundRecord> runner = SessionRunner(*domain, backend, config).Run();
    ASSERT_EQ(pipeline.size(), 3u);
    ASSERT_EQ(runner.size(), 3u);
    for (size_t i = 0; i < runner.size(); ++i) {
      SCOPED_TRACE(method + " round " + std::to_string(i + 1));
      EXPECT_EQ(runner[i].theta, pipeline[i].query.theta);
      EXPECT_EQ(runner[i].a.features, pipeline[i].query.a.features);
      EXPECT_EQ(runner[i].b.features, pipeline[i].query.b.features);
      EXPECT_EQ(runner[i].a.states, pipeline[i].query.a.states);
      EXPECT_EQ(runner[i].info_gain, pipeline[i].query.info_gain);
      EXPECT_EQ(runner[i].answer, pipeline[i].answer);
      EXPECT_EQ(runner[i].belief_mean, pipeline[i].belief_mean);
      EXPECT_EQ(runner[i].accuracy, pipeline[i].accuracy);
      EXPECT_EQ(runner[i].trajectory_accuracy, pipeline[i].trajectory_accuracy);
      EXPECT_EQ(runner[i].distinct_candidates, pipeline[i].query.distinct_candidates);
    }
  }
}

TEST(ExperimentTest, EveryMethodProducesValidQueriesOnNavigation) {
  const std::unique_ptr<Domain> domain = MakeDomain({{"name", "navigation"}});
  LocalPlanningBackend backend(*domain);
  for (Method method : AllMethods()) {
    const SessionConfig config = Config(*domain, MethodName(method), "kmeans:7", 2, 3);
    for (const RoundRecord& r : SessionRunner(*domain, backend, config).Run()) {
      SCOPED_TRACE(MethodName(method) + " round " + std::to_string(r.round));
      EXPECT_EQ(r.method, MethodName(method));
      EXPECT_TRUE(domain->parameter_space().Contains(r.theta));
      ASSERT_EQ(r.a.features.size(), domain->feature_dim());
      ASSERT_EQ(r.b.features.size(), domain->feature_dim());
      EXPECT_TRUE(r.a.features.allFinite() && r.b.features.allFinite());
      EXPECT_NE(r.a.states, r.b.states);
      if (TrajectoryStrategyOf(method) != TrajectoryStrategy::kRandomRollouts) {
        EXPECT_TRUE(r.a.reached_goal && r.b.reached_goal);
      }
      EXPECT_GT(r.info_gain, 0.0);
      EXPECT_LE(r.info_gain, 1.0);
      ASSERT_TRUE(r.accuracy.has_value());
      EXPECT_GE(*r.accuracy, -1.0);
      EXPECT_LE(*r.accuracy, 1.0);
      ASSERT_TRUE(r.trajectory_accuracy.has_value());
      EXPECT_GE(*r.trajectory_accuracy, -1.0);
      EXPECT_LE(*r.trajectory_accuracy, 1.0);
      // Never a wasted query: the two trajectories differ in what is scored.
      EXPECT_NE(r.a.features, r.b.features);
      ASSERT_TRUE(r.distinct_candidates.has_value());
      EXPECT_GE(*r.distinct_candidates, 2);
    }
  }
}

std::map<std::string, int64_t> RoundUtimes(const std::string& db) {
  std::map<std::string, int64_t> out;
  const SessionStore store = SessionStore::Open(db);
  for (const SessionRecord& s : store.ListSessions()) {
    for (const RoundRecord& r : store.LoadRounds(s.id)) {
      out[s.id + "/" + std::to_string(r.round)] = r.utime;
    }
  }
  return out;
}

void Sql(const std::string& db, const std::string& statement) {
  sqlite3* handle = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &handle), SQLITE_OK);
  char* error = nullptr;
  EXPECT_EQ(sqlite3_exec(handle, statement.c_str(), nullptr, nullptr, &error), SQLITE_OK)
      << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(handle);
}

// The other two domains through the experiment tool: every session completes
// with its rounds stored and a CSV row per round.
TEST(ExperimentTest, LunarLanderAndTabletopRunThroughTheExperimentTool) {
  for (const std::string domain : {"lunar-lander", "tabletop"}) {
    const fs::path dir = TempDir("domain-" + domain);
    const std::string db = (dir / "results.db").string();
    std::string err;
    ASSERT_EQ(RunTool("cred-experiment",
                      "--domain " + domain + " --users 1 --methods CRED,RR,MBP-ED --rounds 2 "
                      "--evaluations 3 --jobs 2 --no-progress --db '" + db + "'",
                      dir, &err),
              0)
        << err;
    const SessionStore store = SessionStore::Open(db);
    const auto sessions = store.ListSessions();
    ASSERT_EQ(sessions.size(), 3u) << domain;
    for (const SessionRecord& s : sessions) {
      EXPECT_EQ(s.domain, domain);
      EXPECT_EQ(s.status, SessionStatus::kCompleted) << s.id;
      EXPECT_EQ(store.LoadRounds(s.id).size(), 2u) << s.id;
    }
    std::ifstream csv(dir / "results.csv");
    std::string line;
    int rows = -1;  // the header
    while (std::getline(csv, line)) ++rows;
    EXPECT_EQ(rows, 3 * 2) << domain;
  }
}

TEST(ExperimentTest, ShortExperimentMakesCsvFiguresAndTableAndResumes) {
  const fs::path dir = TempDir("short");
  const std::string db = (dir / "results.db").string();
  const std::string args = "--users 2 --methods CRED,RR,MBP --rounds 4 --seeds 5 --jobs 2 --db '" +
                           db + "'";
  std::string err;
  ASSERT_EQ(RunTool("cred-experiment", args, dir, &err), 0) << err;
  EXPECT_NE(err.find("6 sessions (0 already completed"), std::string::npos) << err;
  EXPECT_NE(err.find("24/24 rounds"), std::string::npos) << err;  // the progress bar

  // The CSV: a header and one row per session and round.
  std::ifstream csv(dir / "results.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line.rfind("session_id,method,user,seed,round,accuracy", 0), 0u) << line;
  EXPECT_NE(line.find(",trajectory_accuracy,distinct_candidates,equal_features"),
            std::string::npos)
      << line;
  int rows = 0;
  std::map<std::string, int> per_method;
  while (std::getline(csv, line)) {
    ++rows;
    ++per_method[line.substr(line.find(',') + 1, line.find(',', line.find(',') + 1) -
                                                     line.find(',') - 1)];
  }
  EXPECT_EQ(rows, 2 * 3 * 4);
  EXPECT_EQ(per_method, (std::map<std::string, int>{{"CRED", 8}, {"MBP", 8}, {"RR", 8}}));

  // The results file has the recorder's schema, one completed session each.
  {
    const SessionStore store = SessionStore::Open(db);
    const auto sessions = store.ListSessions();
    ASSERT_EQ(sessions.size(), 6u);
    for (const SessionRecord& s : sessions) {
      EXPECT_EQ(s.status, SessionStatus::kCompleted) << s.id;
      EXPECT_EQ(s.rounds_completed, 4);
      EXPECT_TRUE(s.true_w.has_value());
      EXPECT_EQ(store.LoadRounds(s.id).size(), 4u);
    }
  }

  // The report: figures and table.
  const std::string out = (dir / "report").string();
  ASSERT_EQ(RunTool("cred-report", "'" + (dir / "results.csv").string() + "' -o '" + out + "'",
                    dir, &err),
            0)
      << err;
  const std::string png = ReadText(out + ".png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const std::string svg = ReadText(out + ".svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("Baselines"), std::string::npos);
  // The domain and the size in the title; panels whose methods were not run
  // are left out and named; whole rounds on the x axis; bands within [-1, 1].
  EXPECT_NE(svg.find("Navigation: reward accuracy"), std::string::npos);
  EXPECT_NE(svg.find("not run: Ablations, Domain randomisation"), std::string::npos);
  EXPECT_EQ(svg.find("Ablations'"), std::string::npos);
  const std::string gp = ReadText(out + ".gp");
  EXPECT_NE(gp.find("set multiplot layout 1,1"), std::string::npos) << gp;
  EXPECT_NE(gp.find("set format x '%.0f'"), std::string::npos) << gp;
  std::istringstream dat(ReadText(out + ".dat"));
  for (std::string row; std::getline(dat, row);) {
    double round = 0, mean = 0, low = 0, high = 0;
    if (std::istringstream(row) >> round >> mean >> low >> high) {
      EXPECT_GE(low, -1.0) << row;
      EXPECT_LE(high, 1.0) << row;
    }
  }
  const std::string table = ReadText(out + ".md");
  for (const char* method : {"| CRED |", "| RR |", "| MBP |"}) {
    EXPECT_NE(table.find(method), std::string::npos) << table;
  }
  EXPECT_EQ(table.find("| CR |"), std::string::npos);
  EXPECT_NE(table.find("first round with mean ≥ 0.9"), std::string::npos);
  // The second accuracy column, and no method asked a pair of equal features.
  EXPECT_NE(table.find("final trajectory accuracy | pairs with equal features |"),
            std::string::npos);
  for (const std::string& row : {std::string("| CRED |"), std::string("| RR |")}) {
    const std::string line = table.substr(table.find(row), table.find('\n', table.find(row)) -
                                                               table.find(row));
    EXPECT_EQ(line.substr(line.size() - 6), " | 0 |") << line;
  }

  // Resuming a finished run redoes nothing.
  const auto before = RoundUtimes(db);
  ASSERT_EQ(RunTool("cred-experiment", args, dir, &err), 0) << err;
  EXPECT_NE(err.find("6 sessions (6 already completed"), std::string::npos) << err;
  EXPECT_EQ(RoundUtimes(db), before);
  // Other settings into the same file are refused, not mixed in.
  EXPECT_EQ(RunTool("cred-experiment", args + " --beta 5", dir, &err), 2) << err;
  EXPECT_NE(err.find("with another configuration"), std::string::npos) << err;
  EXPECT_EQ(RoundUtimes(db), before);

  // An interrupted session (two rounds stored, still running) is completed,
  // and only it runs.
  const std::string cut = "navigation-RR-kmeans1-s5";
  Sql(db, "delete from rounds where session_id = '" + cut + "' and round > 2; "
          "update sessions set status = 'running', finished_utime = NULL, "
          "rounds_completed = NULL where id = '" + cut + "'");
  ASSERT_EQ(RunTool("cred-experiment", args, dir, &err), 0) << err;
  EXPECT_NE(err.find("6 sessions (5 already completed"), std::string::npos) << err;
  const auto after = RoundUtimes(db);
  ASSERT_EQ(after.size(), before.size());
  for (const auto& [key, utime] : before) {
    const bool redone = key == cut + "/3" || key == cut + "/4";
    EXPECT_EQ(after.at(key) != utime, redone) << key;
  }
  const SessionStore store = SessionStore::Open(db);
  EXPECT_EQ(store.LoadSession(cut)->status, SessionStatus::kCompleted);
}

}  // namespace
}  // namespace cred
