// The whole pipeline in one process on memq://: every service class, the
// real navigation domain on the default map, a simulated user, and the
// recorder writing a real SQLite file.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "common/belief.h"
#include "common/query_generator.h"
#include "common/session_store.h"
#include "common/testing/temp_dir.h"
#include "domains/registry.h"
#include "services/belief_sampler/belief_sampler_service.h"
#include "services/wire/channels.h"
#include "services/wire/cli.h"
#include "services/designer/designer.h"
#include "services/planner_worker/planner_worker.h"
#include "services/preference_collector/preference_collector.h"
#include "services/recorder/recorder.h"
#include "services/designer/remote_planning_backend.h"
#include "services/recorder/session_replay.h"
#include "services/wire/transport.h"

namespace cred {
namespace {

struct Pipeline {
  explicit Pipeline(const std::string& db, int workers = 2,
                    nlohmann::json domain_json = {{"name", "navigation"}}, int think_ms = 0)
      : transport("memq://"), domain_config(std::move(domain_json)), domain(MakeDomain(domain_config)) {
    Recorder::Options recorder_options;
    recorder_options.db_path = db;
    recorder = std::make_unique<Recorder>(transport, recorder_options);
    sampler = std::make_unique<BeliefSamplerService>(transport, BeliefSamplerService::Options());
    PreferenceCollector::Options collector_options;
    collector_options.think_ms = think_ms;
    collector = std::make_unique<PreferenceCollector>(transport, collector_options);
    for (int i = 0; i < workers; ++i) {
      PlannerWorker::Options o;
      o.worker_id = "worker-" + std::to_string(i);
      planner_workers.push_back(std::make_unique<PlannerWorker>(transport, *domain, o));
    }
    RemotePlanningBackend::Options b;
    b.domain = domain->name();
    backend = std::make_unique<RemotePlanningBackend>(transport, b);
    transport.Start();
  }
  ~Pipeline() { transport.Stop(); }

  SessionConfig Config(const std::string& session_id, int rounds, const std::string& method,
                       uint64_t seed = 1, int evaluations = 0) {
    SessionFlags flags;
    flags.seed = seed;
    flags.rounds = rounds;
    flags.method = method;
    flags.session_id = session_id;
    flags.evaluations = evaluations;
    return SessionConfigFromFlags(flags, domain_config, *domain);
  }

  // Runs one session on the designer and waits until the recorder has
  // committed every round and the session's end.
  Designer::Summary RunSession(const SessionConfig& config, bool speculate = false) {
    Designer::Options options;
    options.config = config;
    options.speculate = speculate;
    Designer designer(transport, *domain, *backend, options);
    designer.Start();
    const Designer::Summary summary = designer.Wait(600000);
    EXPECT_TRUE(recorder->WaitForCommits(1, static_cast<int64_t>(summary.rounds.size()), 10000));
    return summary;
  }

  LcmTransport transport;
  nlohmann::json domain_config;
  std::unique_ptr<Domain> domain;
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<BeliefSamplerService> sampler;
  std::unique_ptr<PreferenceCollector> collector;
  std::vector<std::unique_ptr<PlannerWorker>> planner_workers;
  std::unique_ptr<RemotePlanningBackend> backend;
};

TEST(PipelineTest, TenRoundCredSessionIsRecordedAndLearns) {
  const testing::TempDir dir("cred_pipeline_test");
  const std::string db = dir.File("ten-rounds.db");
  std::vector<Designer::RoundReport> reports;
  {
    Pipeline p(db);
    const Designer::Summary summary = p.RunSession(p.Config("pipeline-ten", 10, "CRED"));
    ASSERT_TRUE(summary.completed) << summary.error;
    reports = summary.rounds;
  }
  ASSERT_EQ(reports.size(), 10u);
  const SessionStore store = SessionStore::Open(db);
  const auto session = store.LoadSession("pipeline-ten");
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->domain, "navigation");
  EXPECT_EQ(session->method, "CRED");
  ASSERT_TRUE(session->true_w.has_value());
  EXPECT_EQ(session->status, SessionStatus::kCompleted);
  const auto rounds = store.LoadRounds("pipeline-ten");
  ASSERT_EQ(rounds.size(), 10u);
  for (size_t i = 0; i < rounds.size(); ++i) {
    const RoundRecord& r = rounds[i];
    EXPECT_EQ(r.round, static_cast<int>(i) + 1);
    EXPECT_EQ(r.theta.size(), 6);
    ASSERT_TRUE(r.accuracy.has_value());
    // What the designer published is what was stored.
    EXPECT_DOUBLE_EQ(*r.accuracy, *reports[i].accuracy);
    EXPECT_EQ(r.answer, reports[i].answer);
    EXPECT_NEAR(r.info_gain, reports[i].query.info_gain, 1e-12);
    EXPECT_GT(r.info_gain, 0.0);
    EXPECT_LE(r.info_gain, 1.0);
    EXPECT_GT(r.wall_ms, 0.0);
  }
  // The belief learns: accuracy rises over the session, past issue 4's r = 0.8
  // (0.914 for this seed; over session seeds 0-23, round 10 gives 0.79-0.99,
  // mean 0.90, 22 of 24 above 0.8: docs/navigation-experiment.md).
  EXPECT_GT(*rounds.back().accuracy, *rounds.front().accuracy + 0.1);
  EXPECT_GT(*rounds.back().accuracy, 0.8);
  EXPECT_FALSE(store.LoadMessages("pipeline-ten").empty());
  EXPECT_EQ(store.CheckIntegrity(), "ok");
}

// The tabletop domain (MuJoCo scene, layout VAE, CHOMP) through the whole
// pipeline: the designer's environment design over z, planner workers, the
// simulated user-study user and the recorder.
TEST(PipelineTest, TabletopSessionRunsThroughThePipeline) {
  const testing::TempDir dir("cred_pipeline_test");
  const std::string db = dir.File("tabletop.db");
  std::vector<Designer::RoundReport> reports;
  {
    Pipeline p(db, 2, {{"name", "tabletop"}});
    const Designer::Summary summary =
        p.RunSession(p.Config("pipeline-tabletop", 3, "CRED", 1, /*evaluations=*/6));
    ASSERT_TRUE(summary.completed) << summary.error;
    reports = summary.rounds;
  }
  ASSERT_EQ(reports.size(), 3u);
  const SessionStore store = SessionStore::Open(db);
  const auto rounds = store.LoadRounds("pipeline-tabletop");
  ASSERT_EQ(rounds.size(), 3u);
  for (const RoundRecord& r : rounds) {
    EXPECT_EQ(r.theta.size(), 20);
    EXPECT_EQ(r.a.features.size(), 4);
    EXPECT_TRUE(r.a.reached_goal && r.b.reached_goal);
    EXPECT_NE(r.a.features, r.b.features);
    EXPECT_GT(r.info_gain, 0.0);
    ASSERT_TRUE(r.accuracy.has_value());
  }
  EXPECT_EQ(store.LoadSession("pipeline-tabletop")->domain, "tabletop");
}

// Speculation prepares the next query for both answers while one is
// awaited; the queries asked must be exactly those of the pipeline without
// it, whether the user thinks long enough for both branches (they are used)
// or answers at once (a branch of the other answer is cancelled).
TEST(PipelineTest, SpeculationAsksExactlyTheQueriesItWouldWithout) {
  const testing::TempDir dir("cred_pipeline_test");
  for (const char* method : {"CRED", "MBP-DR"}) {
    SCOPED_TRACE(method);
    std::vector<RoundRecord> plain;
    {
      Pipeline p(dir.File(std::string(method) + "-plain.db"));
      ASSERT_TRUE(p.RunSession(p.Config("speculation", 5, method, 3)).completed);
      plain = SessionStore::OpenReadOnly(dir.File(std::string(method) + "-plain.db")).LoadRounds("speculation");
    }
    ASSERT_EQ(plain.size(), 5u);
    for (const int think_ms : {0, 1500}) {
      SCOPED_TRACE(think_ms);
      const std::string db = dir.File(std::string(method) + "-" + std::to_string(think_ms) + ".db");
      Designer::Summary summary;
      {
        Pipeline p(db, 2, {{"name", "navigation"}}, think_ms);
        summary = p.RunSession(p.Config("speculation", 5, method, 3), /*speculate=*/true);
        ASSERT_TRUE(summary.completed) << summary.error;
      }
      const auto rounds = SessionStore::OpenReadOnly(db).LoadRounds("speculation");
      ASSERT_EQ(rounds.size(), plain.size());
      for (size_t i = 0; i < rounds.size(); ++i) {
        EXPECT_EQ(rounds[i].theta, plain[i].theta) << "round " << i + 1;
        EXPECT_EQ(rounds[i].a.features, plain[i].a.features) << "round " << i + 1;
        EXPECT_EQ(rounds[i].b.features, plain[i].b.features) << "round " << i + 1;
        EXPECT_EQ(rounds[i].answer, plain[i].answer) << "round " << i + 1;
        EXPECT_EQ(rounds[i].belief_mean, plain[i].belief_mean) << "round " << i + 1;
        EXPECT_EQ(rounds[i].info_gain, plain[i].info_gain) << "round " << i + 1;
      }
      const QuerySpeculation::Stats& sp = summary.speculation;
      EXPECT_EQ(sp.rounds, 4);  // every round but the last has a next one
      EXPECT_EQ(sp.used + sp.missed, 4);
      EXPECT_EQ(summary.next_query_ms.size(), 4u);
      // 1.5 s is time enough for both branches of a navigation round.
      if (think_ms > 0) {
        EXPECT_EQ(sp.used, 4);
      }
    }
  }
}

// With q > 1 the designer sends each environment of a BO batch to the
// workers as soon as the kriging believer has chosen it. The query must be
// the one the same generator makes planning in-process, batch by batch.
TEST(PipelineTest, StreamedBatchBoAsksWhatInProcessPlanningAsks) {
  const testing::TempDir dir("cred_pipeline_test");
  Pipeline p(dir.File("stream.db"), 3);
  const Belief belief = BeliefSampler().Sample(p.domain->feature_dim(), {});
  // A large budget streams both batch sizes here; 0 makes every batch wait
  // and go out whole.
  for (const double deliveries : {1e9, 0.0}) {
    RemotePlanningBackend::Options b;
    b.domain = p.domain->name();
    b.stream_deliveries_per_plan_ms = deliveries;
    b.min_part_ms = 0;  // split even navigation's microsecond plans
    b.worker_timeout_ms = 5000;  // all 3 stay live however loaded the machine
    RemotePlanningBackend backend(p.transport, b);
    ASSERT_TRUE(backend.WaitForWorkers(3, 10000));
    for (const int q : {3, 8}) {
      SCOPED_TRACE("q = " + std::to_string(q) + (deliveries > 0 ? ", streamed" : ", whole"));
      QueryGenerator::Options options;
      options.method = Method::kCred;
      options.environment_evaluations = 21;  // 5 initial, then 16 guided
      options.bo_batch = q;
      options.seed = 9;
      // A session of its own: the workers keep the results of the requests
      // they answered by (session, process, request id).
      backend.BeginRound(deliveries > 0 ? "streamed" : "whole", q);
      const Query remote = QueryGenerator(*p.domain, backend, options).Generate(belief, q);
      LocalPlanningBackend local(*p.domain);
      const Query in_process = QueryGenerator(*p.domain, local, options).Generate(belief, q);
      EXPECT_EQ(remote.theta, in_process.theta);
      EXPECT_EQ(remote.a.features, in_process.a.features);
      EXPECT_EQ(remote.b.features, in_process.b.features);
      EXPECT_EQ(remote.info_gain, in_process.info_gain);
      EXPECT_EQ(remote.environments_evaluated, 21);
    }
    // Streamed, each of the 2 × 16 guided environments goes out in a piece
    // for each of the 3 workers; collected, a batch is shared as by Run.
    const RemotePlanningBackend::Stats stats = backend.stats();
    if (deliveries > 0) {
      EXPECT_GT(stats.requests_sent, 2 * 16 * 3);
    } else {
      EXPECT_LT(stats.requests_sent, 2 * 16 * 3);
    }
  }
}

// `count` jobs of optimal plans for 4 random weights each in the domain's
// default environment, seeded 0, 1, ...
std::vector<PlanJob> OptimalPlanJobs(const Domain& domain, int count) {
  std::vector<PlanJob> jobs;
  for (int j = 0; j < count; ++j) {
    PlanJob job;
    job.kind = PlanJob::Kind::kOptimal;
    job.theta = domain.default_theta();
    job.weights = Eigen::MatrixXd::Random(4, domain.feature_dim());
    job.seed = static_cast<uint64_t>(j);
    jobs.push_back(job);
  }
  return jobs;
}

// A stream sends each job as it is added where that sends no more requests
// than the batch sent whole would, whatever the delivery budget: navigation's
// plans take microseconds, each job goes out as one request either way, and
// sent at once they plan while the designer chooses the next environment
// (collected, a batch of them used to wait for its last choice and then for
// every round trip at once). Where streaming would split jobs into more
// requests, the budget still decides.
TEST(PipelineTest, PlansTooShortToSplitStreamWhateverTheDeliveryBudget) {
  const testing::TempDir dir("cred_pipeline_test");
  Pipeline p(dir.File("short.db"), 2);
  const std::vector<PlanJob> jobs = OptimalPlanJobs(*p.domain, 4);
  LocalPlanningBackend local(*p.domain);
  const auto expected = local.Run(jobs);
  for (const double min_part_ms : {2.0, 0.0}) {
    // 2 ms (the default): a 4-trajectory navigation job is one piece.
    // 0: split into a piece for each worker, more requests than whole.
    SCOPED_TRACE("min_part_ms = " + std::to_string(min_part_ms));
    RemotePlanningBackend::Options b;
    b.domain = p.domain->name();
    b.stream_deliveries_per_plan_ms = 0;  // no extra request is worth it
    b.min_part_ms = min_part_ms;
    b.worker_timeout_ms = 5000;
    RemotePlanningBackend backend(p.transport, b);
    ASSERT_TRUE(backend.WaitForWorkers(2, 10000));
    backend.BeginRound(min_part_ms > 0 ? "short-streamed" : "short-whole", 1);
    backend.Run({jobs[0]});  // a measured plan time
    const int64_t before = backend.stats().requests_sent;
    const std::unique_ptr<PlanStream> stream = backend.Stream(static_cast<int>(jobs.size()));
    for (size_t j = 0; j < jobs.size(); ++j) {
      stream->Add(jobs[j]);
      // Streamed: the job is on its way before the next is added.
      EXPECT_EQ(backend.stats().requests_sent - before,
                min_part_ms > 0 ? static_cast<int64_t>(j) + 1 : 0)
          << "after adding job " << j;
    }
    const auto out = stream->Finish();
    ASSERT_EQ(out.size(), jobs.size());
    for (size_t j = 0; j < jobs.size(); ++j) {
      ASSERT_EQ(out[j].size(), expected[j].size()) << "job " << j;
      for (size_t t = 0; t < out[j].size(); ++t) {
        EXPECT_EQ(out[j][t].features, expected[j][t].features) << "job " << j << ", plan " << t;
      }
    }
  }
}

// PlanStream::Finish hands each environment over as soon as its plans are
// in, so the designer scores it while the batch's later ones are planned:
// every job once, before Finish returns, with the trajectories it returns.
TEST(PipelineTest, AStreamHandsOverEachJobOnceWithTheTrajectoriesItReturns) {
  const testing::TempDir dir("cred_pipeline_test");
  Pipeline p(dir.File("handover.db"), 3);
  RemotePlanningBackend::Options b;
  b.domain = p.domain->name();
  b.stream_deliveries_per_plan_ms = 1e9;  // streamed, in pieces for each worker
  b.min_part_ms = 0;
  b.worker_timeout_ms = 5000;
  RemotePlanningBackend backend(p.transport, b);
  ASSERT_TRUE(backend.WaitForWorkers(3, 10000));
  backend.BeginRound("handover", 1);
  const std::vector<PlanJob> jobs = OptimalPlanJobs(*p.domain, 5);
  backend.Run({jobs[0]});  // a measured plan time: later batches stream
  const std::unique_ptr<PlanStream> stream = backend.Stream(static_cast<int>(jobs.size()));
  for (const PlanJob& job : jobs) stream->Add(job);
  std::vector<int> calls(jobs.size(), 0);
  std::vector<std::vector<Trajectory>> handed(jobs.size());
  const auto out = stream->Finish([&](size_t j, const std::vector<Trajectory>& trajectories) {
    ASSERT_LT(j, jobs.size());
    ++calls[j];
    handed[j] = trajectories;
  });
  LocalPlanningBackend local(*p.domain);
  const auto expected = local.Run(jobs);
  ASSERT_EQ(out.size(), jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) {
    SCOPED_TRACE("job " + std::to_string(j));
    EXPECT_EQ(calls[j], 1);
    ASSERT_EQ(handed[j].size(), 4u);
    ASSERT_EQ(out[j].size(), 4u);
    for (size_t t = 0; t < 4; ++t) {
      EXPECT_EQ(handed[j][t].features, out[j][t].features);
      EXPECT_EQ(out[j][t].features, expected[j][t].features);
    }
  }
  EXPECT_GT(backend.stats().requests_sent, static_cast<int64_t>(jobs.size()));  // in pieces
}

// A session's first requests wait at their worker behind one another for
// many times resend_after_ms while no planning time is known yet: that is no
// reason to send them again (round 1 used to re-send 35 requests at W = 16).
// Once the first result gives the planning time, queued requests are not
// taken for lost either.
TEST(PipelineTest, QueuedRequestsAreNotResentBeforeOrAfterThePlanningTimeIsKnown) {
  const testing::TempDir dir("cred_pipeline_test");
  Pipeline p(dir.File("queued.db"), 0);
  PlannerWorker::Options o;
  o.worker_id = "slow-worker";
  o.sleep_plan_ms = 10;  // 20 trajectories a Run: 200 ms at the one worker
  PlannerWorker worker(p.transport, *p.domain, o);
  RemotePlanningBackend::Options b;
  b.domain = p.domain->name();
  b.worker_timeout_ms = 5000;
  RemotePlanningBackend backend(p.transport, b);
  ASSERT_TRUE(backend.WaitForWorkers(1, 10000));
  backend.BeginRound("queued", 1);
  std::vector<PlanJob> jobs(5);
  for (size_t j = 0; j < jobs.size(); ++j) {
    jobs[j].theta = p.domain->default_theta();
    jobs[j].weights = Eigen::MatrixXd::Random(4, p.domain->feature_dim());
    jobs[j].seed = j;
  }
  for (int run = 0; run < 2; ++run) {
    SCOPED_TRACE("run " + std::to_string(run));
    const auto out = backend.Run(jobs);
    ASSERT_EQ(out.size(), jobs.size());
    for (const auto& trajectories : out) EXPECT_EQ(trajectories.size(), 4u);
    EXPECT_EQ(backend.stats().resent, 0);
  }
}

// A worker whose heartbeat names a plan URL the designer cannot open (a typo
// in a deployment) gets no work: its share goes to the workers that can be
// reached, every plan comes back, and the worker is named with why.
TEST(PipelineTest, AWorkerWhosePlanUrlCannotBeOpenedGetsNoWork) {
  const testing::TempDir dir("cred_pipeline_test");
  Pipeline p(dir.File("unreachable.db"), 1);
  RemotePlanningBackend::Options b;
  b.domain = p.domain->name();
  b.min_part_ms = 0;  // split even navigation's microsecond plans: the ghost gets a share
  b.worker_timeout_ms = 5000;
  RemotePlanningBackend backend(p.transport, b);
  std::atomic<bool> beating{true};
  std::thread ghost([&] {
    HeaderStamper stamper("ghost");
    while (beating) {
      heartbeat_t beat{};
      beat.header = stamper.Make("", 0);
      beat.role = kPlannerWorkerRole;
      beat.worker_id = "ghost";
      beat.domain = p.domain->name();
      beat.plan_url = "udpm://300.1.2.3:7701?ttl=0";  // not an IPv4 address: LCM cannot open it
      beat.state = heartbeat_t::STATE_IDLE;
      p.transport.Publish(channels::kHeartbeat, beat);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  const bool both_live = backend.WaitForWorkers(2, 10000);
  backend.BeginRound("unreachable", 1);
  const ParameterSpace& space = p.domain->parameter_space();
  std::vector<PlanJob> jobs(4);
  for (size_t j = 0; j < jobs.size(); ++j) {
    jobs[j].theta = space.lower + (space.upper - space.lower) * (0.2 + 0.2 * static_cast<double>(j));
    jobs[j].weights = Eigen::MatrixXd::Random(2, p.domain->feature_dim());
  }
  std::vector<std::vector<Trajectory>> results;
  EXPECT_NO_THROW(results = backend.Run(jobs));
  beating = false;
  ghost.join();
  ASSERT_TRUE(both_live);
  ASSERT_EQ(results.size(), jobs.size());
  for (const std::vector<Trajectory>& r : results) EXPECT_EQ(r.size(), 2u);
  const std::vector<std::string> mismatched = backend.MismatchedWorkers();
  ASSERT_EQ(mismatched.size(), 1u);
  EXPECT_EQ(mismatched[0].rfind("ghost ", 0), 0u) << mismatched[0];
  EXPECT_NE(mismatched[0].find("cannot be opened"), std::string::npos) << mismatched[0];
  EXPECT_EQ(backend.LiveWorkers(), std::vector<std::string>{"worker-0"});
  EXPECT_GE(backend.stats().reassigned, 1);
}

// A recorded session replayed onto a fresh bus is recorded again, round for
// round, by a second recorder: the raw messages carry the whole session.
TEST(PipelineTest, AReplayedSessionIsRecordedAgainIdentically) {
  const testing::TempDir dir("cred_pipeline_test");
  const std::string original = dir.File("original.db");
  {
    Pipeline p(original);
    const Designer::Summary summary = p.RunSession(p.Config("pipeline-replay", 3, "CRED"));
    ASSERT_TRUE(summary.completed) << summary.error;
  }
  const std::string copy = dir.File("replayed.db");
  SessionReplay::Summary replayed;
  {
    LcmTransport bus("memq://");
    Recorder::Options recorder_options;
    recorder_options.db_path = copy;
    Recorder recorder(bus, recorder_options);
    bus.Start();
    SessionReplay::Options options;
    options.speed = 0.0;
    replayed = SessionReplay(options).Replay(SessionStore::Open(original), "pipeline-replay", bus);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    bus.Stop();
  }
  const SessionStore a = SessionStore::Open(original);
  const SessionStore b = SessionStore::Open(copy);
  // The session's messages and the heartbeats heard while it ran, each
  // start, round and end acknowledged by the second recorder.
  EXPECT_EQ(replayed.messages, static_cast<int64_t>(PlaybackMessages(a, "pipeline-replay", true).size()));
  EXPECT_GT(replayed.per_channel[channels::kHeartbeat], 0);
  EXPECT_TRUE(replayed.recorder_heard);
  EXPECT_TRUE(replayed.unconfirmed.empty());
  EXPECT_EQ(replayed.resent, 0);
  const auto rounds_a = a.LoadRounds("pipeline-replay");
  const auto rounds_b = b.LoadRounds("pipeline-replay");
  ASSERT_EQ(rounds_a.size(), 3u);
  ASSERT_EQ(rounds_b.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(rounds_b[i].theta, rounds_a[i].theta);
    EXPECT_EQ(rounds_b[i].a.features, rounds_a[i].a.features);
    EXPECT_EQ(rounds_b[i].b.features, rounds_a[i].b.features);
    EXPECT_EQ(rounds_b[i].answer, rounds_a[i].answer);
    EXPECT_EQ(rounds_b[i].belief_mean, rounds_a[i].belief_mean);
    EXPECT_EQ(rounds_b[i].accuracy, rounds_a[i].accuracy);
  }
  const auto session = b.LoadSession("pipeline-replay");
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->status, SessionStatus::kCompleted);
}

// Garbage, foreign and malformed messages arrive on every channel while a
// session runs: each is rejected with a reason, nothing crashes, and the
// session completes with every round recorded.
TEST(PipelineTest, MalformedAndForeignMessagesAreRejectedWithoutACrash) {
  const testing::TempDir dir("cred_pipeline_test");
  const std::string db = dir.File("hostile.db");
  Pipeline p(db);
  Designer::Options options;
  options.config = p.Config("pipeline-hostile", 4, "CR");
  Designer designer(p.transport, *p.domain, *p.backend, options);
  const int64_t errors_before = p.transport.errors_reported();
  HeaderStamper intruder("intruder");
  auto hostile = [&](int round) {
    // Bytes that decode as nothing.
    const uint8_t junk[] = {0xde, 0xad, 0xbe, 0xef, 0x01, 0x02};
    for (const char* channel : channels::kAll) p.transport.Publish(channel, junk, sizeof junk);
    // A well-formed answer of another session, and one with an answer code of 7.
    preference_t foreign{};
    foreign.header = intruder.Make("someone-else", round);
    foreign.answer = preference_t::PREFER_A;
    foreign.source = "intruder";
    p.transport.Publish(channels::kPreference, foreign);
    preference_t bad_code = foreign;
    bad_code.header = intruder.Make("pipeline-hostile", round);
    bad_code.answer = 7;
    p.transport.Publish(channels::kPreference, bad_code);
    // A belief of the wrong dimension with NaN, for this session.
    belief_t bad_belief{};
    bad_belief.header = intruder.Make("pipeline-hostile", round + 1);
    bad_belief.num_samples = 2;
    bad_belief.dim = 3;
    bad_belief.samples = {{0.1f, NAN, 0.0f}, {0.0f, 0.0f, 0.0f}};
    bad_belief.mean = {0.0, 0.0, 0.0};
    bad_belief.num_answers = round;
    p.transport.Publish(channels::kBelief, bad_belief);
    // A plan request of the wrong dimension addressed to a real worker.
    plan_request_t bad_request{};
    bad_request.header = intruder.Make("pipeline-hostile", round);
    bad_request.request_id = 999999;
    bad_request.worker_id = "worker-0";
    bad_request.domain = "navigation";
    bad_request.theta_dim = 2;
    bad_request.theta = {0.5, 0.5};
    bad_request.num_weights = 1;
    bad_request.dim = 5;
    bad_request.weights = {{-1, 0, 0, 0, 0}};
    p.transport.Publish(channels::kPlanRequest, bad_request);
  };
  hostile(0);
  designer.Start();
  for (int i = 1; i <= 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    hostile(i);
  }
  const Designer::Summary summary = designer.Wait(300000);
  ASSERT_TRUE(summary.completed) << summary.error;
  EXPECT_EQ(summary.rounds.size(), 4u);
  EXPECT_GT(p.transport.errors_reported(), errors_before);  // the junk bytes
  EXPECT_GT(p.planner_workers[0]->requests_rejected(), 0);
  EXPECT_GT(p.collector->rejected() + p.sampler->rejected() + designer.rejected(), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  p.recorder->Flush();
  const SessionStore store = SessionStore::Open(db);
  EXPECT_EQ(store.LoadRounds("pipeline-hostile").size(), 4u);
  EXPECT_EQ(store.CheckIntegrity(), "ok");
}

// The navigation domain with a bug: every plan's path starts at NaN. The
// collector would refuse its queries, and an answer is awaited with no limit
// by default, so the designer must catch such a query itself.
class NanPathDomain : public Domain {
 public:
  explicit NanPathDomain(const Domain& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  const ParameterSpace& parameter_space() const override { return inner_.parameter_space(); }
  const std::vector<std::string>& feature_names() const override { return inner_.feature_names(); }
  Eigen::VectorXd default_theta() const override { return inner_.default_theta(); }
  std::shared_ptr<const Environment> MakeEnvironment(const Eigen::VectorXd& theta) const override {
    return inner_.MakeEnvironment(theta);
  }
  Trajectory Plan(const Environment& env, const Eigen::VectorXd& w) const override {
    Trajectory t = inner_.Plan(env, w);
    if (!t.path.empty()) t.path.front().x() = std::nan("");
    return t;
  }
  std::vector<Trajectory> RandomRollouts(const Environment& env, int count, uint64_t seed) const override {
    return inner_.RandomRollouts(env, count, seed);
  }
  Trajectory EpsilonGreedyRollout(const Environment& env, const Eigen::VectorXd& w, double epsilon,
                                  uint64_t seed) const override {
    return inner_.EpsilonGreedyRollout(env, w, epsilon, seed);
  }
  FeatureRanges feature_ranges() const override { return inner_.feature_ranges(); }
  std::string DrawSvg(const Environment& env, const std::vector<const Trajectory*>& t) const override {
    return inner_.DrawSvg(env, t);
  }

 private:
  const Domain& inner_;
};

TEST(PipelineTest, AMalformedQueryOfTheDesignersOwnEndsTheSessionWithTheReason) {
  const testing::TempDir dir("cred_pipeline_test");
  const std::string db = dir.File("nan.db");
  Pipeline p(db, 0);
  const NanPathDomain buggy(*p.domain);
  LocalPlanningBackend local(buggy, LocalPlanningBackend::Options{1});
  Designer::Options options;
  options.config = p.Config("pipeline-nan-path", 3, "CR", 1, 2);
  Designer designer(p.transport, buggy, local, options);
  designer.Start();
  // Without the check the session would wait for an answer that never comes.
  const Designer::Summary summary = designer.Wait(20000);
  EXPECT_FALSE(summary.completed);
  EXPECT_TRUE(summary.rounds.empty());
  EXPECT_NE(summary.error.find("round 1: the query built is malformed"), std::string::npos) << summary.error;
  EXPECT_NE(summary.error.find("path: NaN or infinite point"), std::string::npos) << summary.error;
  EXPECT_EQ(p.collector->rejected(), 0);  // nothing malformed was published
  ASSERT_TRUE(p.recorder->WaitForCommits(1, 0, 10000));
  p.recorder->Flush();
  const SessionStore store = SessionStore::Open(db);
  const std::optional<SessionRecord> stored = store.LoadSession("pipeline-nan-path");
  ASSERT_TRUE(stored.has_value());
  EXPECT_EQ(stored->status, SessionStatus::kAborted);
  EXPECT_NE(stored->end_detail.find("the query built is malformed"), std::string::npos) << stored->end_detail;
  EXPECT_TRUE(store.LoadRounds("pipeline-nan-path").empty());
  EXPECT_EQ(store.CheckIntegrity(), "ok");
}

}  // namespace
}  // namespace cred
