// The round protocol in one process on memq:// (docs/protocol.md): services
// destroyed mid-session and made anew (as a restarted process starts, knowing
// nothing), a designer resumed from the database, and sessions the recorder
// refuses. Each session must end with exactly the rounds of an uninterrupted
// run of the same seed, read back from the real SQLite file. The same faults
// across processes, with real datagram loss and SIGKILL, are in
// tests/fault_injection.sh.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <sstream>

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/domain_fingerprint.h"
#include "common/session_store.h"
#include "common/testing/temp_dir.h"
#include "domains/registry.h"
#include "services/belief_sampler/belief_sampler_service.h"
#include "services/designer/designer.h"
#include "services/designer/remote_planning_backend.h"
#include "services/planner_worker/planner_worker.h"
#include "services/preference_collector/preference_collector.h"
#include "services/recorder/recorder.h"
#include "services/wire/channels.h"
#include "services/wire/cli.h"
#include "services/wire/transport.h"

namespace cred {
namespace {

constexpr int kRounds = 6;

struct Pipeline {
  explicit Pipeline(const std::string& db_path)
      : db(db_path),
        transport("memq://"),
        domain_config({{"name", "navigation"}}),
        domain(MakeDomain(domain_config)),
        fingerprint(DomainFingerprint(*domain)) {
    MakeRecorder();
    MakeSampler();
    MakeCollector();
    PlannerWorker::Options o;
    o.worker_id = "worker-0";
    o.fingerprint = fingerprint;
    worker = std::make_unique<PlannerWorker>(transport, *domain, o);
    RemotePlanningBackend::Options b;
    b.domain = domain->name();
    b.fingerprint = fingerprint;
    backend = std::make_unique<RemotePlanningBackend>(transport, b);
    transport.Start();
  }
  ~Pipeline() { transport.Stop(); }

  void MakeRecorder() {
    Recorder::Options o;
    o.db_path = db;
    recorder = std::make_unique<Recorder>(transport, o);
  }
  void MakeSampler() {
    sampler = std::make_unique<BeliefSamplerService>(transport, BeliefSamplerService::Options());
  }
  void MakeCollector() {
    collector = std::make_unique<PreferenceCollector>(transport, PreferenceCollector::Options());
  }

  SessionConfig Config(const std::string& session_id, int rounds = kRounds) const {
    SessionFlags flags;
    flags.seed = 5;
    flags.rounds = rounds;
    flags.session_id = session_id;
    flags.evaluations = 8;  // a short round: the protocol is under test, not BO
    return SessionConfigFromFlags(flags, domain_config, *domain);
  }

  // Runs one session; on_round(k) runs after round k (on the designer's queue).
  Designer::Summary Run(const SessionConfig& config, std::function<void(int)> on_round = {},
                        std::vector<Designer::RoundReport> resume = {}) {
    Designer::Options options;
    options.config = config;
    options.fingerprint = fingerprint;
    options.deadline_ms = 30000;
    options.resume = std::move(resume);
    Designer designer(transport, *domain, *backend, options, [&](const Designer::RoundReport& r) {
      if (on_round) on_round(r.round);
    });
    designer.Start();
    return designer.Wait(120000);
  }

  std::string db;
  LcmTransport transport;
  nlohmann::json domain_config;
  std::unique_ptr<Domain> domain;
  std::string fingerprint;
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<BeliefSamplerService> sampler;
  std::unique_ptr<PreferenceCollector> collector;
  std::unique_ptr<PlannerWorker> worker;
  std::unique_ptr<RemotePlanningBackend> backend;
};

// What must match between two runs of the same seed.
struct StoredRound {
  int round;
  int answer;
  Eigen::VectorXd theta, a, b, belief_mean;
  bool operator==(const StoredRound& o) const {
    return round == o.round && answer == o.answer && theta == o.theta && a == o.a && b == o.b &&
           belief_mean == o.belief_mean;
  }
};

std::vector<StoredRound> Stored(const std::string& db, const std::string& session) {
  std::vector<StoredRound> out;
  for (const RoundRecord& r : SessionStore::Open(db).LoadRounds(session)) {
    out.push_back({r.round, r.answer, r.theta, r.a.features, r.b.features, r.belief_mean});
  }
  return out;
}

class ProtocolTest : public ::testing::Test {
 protected:
  // The uninterrupted session, once for all tests.
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir("cred_protocol_test");
    Pipeline p(dir_->File("reference.db"));
    const Designer::Summary s = p.Run(p.Config("s"));
    ASSERT_TRUE(s.completed) << s.error;
    reference_ = new std::vector<StoredRound>(Stored(p.db, "s"));
    ASSERT_EQ(reference_->size(), static_cast<size_t>(kRounds));
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete dir_;
  }

  // Runs session "s" with `fault` after round `at`, expecting the reference.
  void ExpectReferenceWith(const std::string& name, int at,
                           const std::function<void(Pipeline&)>& fault) {
    Pipeline p(dir_->File(name + ".db"));
    const Designer::Summary s = p.Run(p.Config("s"), [&](int round) {
      if (round == at) fault(p);
    });
    ASSERT_TRUE(s.completed) << s.error;
    EXPECT_EQ(s.rounds.size(), static_cast<size_t>(kRounds));
    const auto stored = Stored(p.db, "s");
    EXPECT_TRUE(stored == *reference_) << name << ": the rounds differ from the uninterrupted run";
    EXPECT_EQ(SessionStore::Open(p.db).LoadSession("s")->status, SessionStatus::kCompleted);
  }

  static testing::TempDir* dir_;
  static std::vector<StoredRound>* reference_;
};
testing::TempDir* ProtocolTest::dir_ = nullptr;
std::vector<StoredRound>* ProtocolTest::reference_ = nullptr;

TEST_F(ProtocolTest, ARestartedBeliefSamplerRebuildsFromTheDesignersHistory) {
  ExpectReferenceWith("sampler", 3, [](Pipeline& p) {
    p.sampler.reset();  // everything it held is gone
    p.MakeSampler();
  });
}

TEST_F(ProtocolTest, ARestartedCollectorJoinsAtTheOpenRound) {
  ExpectReferenceWith("collector", 2, [](Pipeline& p) {
    p.collector.reset();
    p.MakeCollector();
  });
}

TEST_F(ProtocolTest, ARestartedRecorderGetsTheRoundsItMissed) {
  ExpectReferenceWith("recorder", 2, [](Pipeline& p) {
    p.recorder.reset();
    p.MakeRecorder();
  });
}

TEST_F(ProtocolTest, AResumedDesignerAsksOnlyTheRoundsNotStored) {
  const std::string db = dir_->File("resume.db");
  std::vector<Designer::RoundReport> first_rounds;
  {
    Pipeline p(db);
    // The first designer is interrupted after round 3 (as by SIGINT).
    Designer::Options options;
    options.config = p.Config("s");
    options.fingerprint = p.fingerprint;
    Designer designer(p.transport, *p.domain, *p.backend, options,
                      [&](const Designer::RoundReport& r) {
                        if (r.round == 3) designer.Interrupt("test interrupt");
                      });
    designer.Start();
    const Designer::Summary s = designer.Wait(120000);
    EXPECT_TRUE(s.interrupted);
    EXPECT_FALSE(s.completed);
    first_rounds = s.rounds;
  }
  {
    const SessionStore store = SessionStore::Open(db);
    EXPECT_EQ(store.LoadSession("s")->status, SessionStatus::kInterrupted);
    ASSERT_GE(store.CountRounds("s"), 3);
  }
  // Everything restarts: a fresh sampler (no answers) and collector. The new
  // designer continues from the stored rounds.
  Pipeline p(db);
  const std::vector<Designer::RoundReport> resume =
      Designer::ReportsFromStore(SessionStore::Open(db).LoadRounds("s"));
  const size_t resumed = resume.size();
  const Designer::Summary s = p.Run(p.Config("s"), {}, resume);
  ASSERT_TRUE(s.completed) << s.error;
  EXPECT_EQ(s.rounds.size(), static_cast<size_t>(kRounds));
  EXPECT_EQ(p.collector->answered(), static_cast<int64_t>(kRounds - resumed))
      << "rounds already stored must not be asked again";
  EXPECT_TRUE(Stored(db, "s") == *reference_);
  EXPECT_EQ(SessionStore::Open(db).LoadSession("s")->status, SessionStatus::kCompleted);
}

// The reference session as a designer SIGKILLed after the recorder stored the
// last round and before the session end leaves it: every round, status running.
void CopyWithEveryRoundStored(const std::string& reference, const std::string& db) {
  std::filesystem::copy_file(reference, db);
  SessionStore store = SessionStore::Open(db);
  store.FinishSession("s", SessionStatus::kInterrupted, 1, kRounds, "killed");
  ASSERT_TRUE(store.ReopenSession("s"));
}

TEST_F(ProtocolTest, ADesignerResumedWithEveryRoundStoredOnlyEndsTheSession) {
  const std::string db = dir_->File("all-stored.db");
  ASSERT_NO_FATAL_FAILURE(CopyWithEveryRoundStored(dir_->File("reference.db"), db));
  Pipeline p(db);
  const std::vector<Designer::RoundReport> resume =
      Designer::ReportsFromStore(SessionStore::Open(db).LoadRounds("s"));
  ASSERT_EQ(resume.size(), static_cast<size_t>(kRounds));
  const Designer::Summary s = p.Run(p.Config("s"), {}, resume);
  ASSERT_TRUE(s.completed) << s.error;
  EXPECT_EQ(s.rounds.size(), static_cast<size_t>(kRounds));
  EXPECT_EQ(p.collector->answered(), 0) << "no round is left to ask";
  EXPECT_TRUE(Stored(db, "s") == *reference_);
  EXPECT_EQ(SessionStore::Open(db).LoadSession("s")->status, SessionStatus::kCompleted);
}

// The same without a recorder (`cred run --no-recorder --resume`): the end is
// sent at Start, nothing is asked, and the database is left as it was.
TEST_F(ProtocolTest, ADesignerWithoutARecorderResumedWithEveryRoundOnlyEndsTheSession) {
  const std::string db = dir_->File("all-stored-no-recorder.db");
  ASSERT_NO_FATAL_FAILURE(CopyWithEveryRoundStored(dir_->File("reference.db"), db));
  Pipeline p(db);
  p.recorder.reset();
  std::vector<session_end_t> ends;
  std::mutex ends_mutex;
  const SubscriptionId watch = p.transport.Subscribe<session_end_t>(
      channels::kSessionEnd, [&](const session_end_t& end, const RawView&) {
        std::lock_guard<std::mutex> lock(ends_mutex);
        ends.push_back(end);
      });
  Designer::Options options;
  options.config = p.Config("s");
  options.fingerprint = p.fingerprint;
  options.require_recorder = false;
  options.deadline_ms = 30000;
  options.resume = Designer::ReportsFromStore(SessionStore::Open(db).LoadRounds("s"));
  ASSERT_EQ(options.resume.size(), static_cast<size_t>(kRounds));
  Designer designer(p.transport, *p.domain, *p.backend, options);
  designer.Start();
  const Designer::Summary s = designer.Wait(20000);
  p.transport.Unsubscribe(watch);
  ASSERT_TRUE(s.completed) << s.error;
  EXPECT_EQ(s.rounds.size(), static_cast<size_t>(kRounds));
  EXPECT_EQ(p.collector->answered(), 0) << "no round is left to ask";
  {
    std::lock_guard<std::mutex> lock(ends_mutex);
    ASSERT_EQ(ends.size(), 1u);
    EXPECT_EQ(ends[0].why, session_end_t::WHY_COMPLETED);
    EXPECT_EQ(ends[0].rounds_completed, kRounds);
  }
  EXPECT_TRUE(Stored(db, "s") == *reference_);
  EXPECT_EQ(SessionStore::Open(db).LoadSession("s")->status, SessionStatus::kRunning)
      << "nothing stores the end without a recorder";
}

TEST_F(ProtocolTest, TheRecorderRefusesAConflictingRerunAndACompletedSession) {
  const std::string db = dir_->File("conflict.db");
  Pipeline p(db);
  ASSERT_TRUE(p.Run(p.Config("s")).completed);
  const auto before = Stored(db, "s");
  // The same id with other settings: refused, nothing changes.
  const Designer::Summary conflicting = p.Run(p.Config("s", kRounds + 2));
  EXPECT_FALSE(conflicting.completed);
  EXPECT_NE(conflicting.error.find("refused session 's'"), std::string::npos) << conflicting.error;
  // The same settings again: already completed, refused too.
  const Designer::Summary again = p.Run(p.Config("s"));
  EXPECT_FALSE(again.completed);
  EXPECT_NE(again.error.find("already completed"), std::string::npos) << again.error;
  EXPECT_TRUE(Stored(db, "s") == before);
  EXPECT_EQ(SessionStore::Open(db).LoadSession("s")->status, SessionStatus::kCompleted);
}

TEST_F(ProtocolTest, WithoutASamplerTheSessionEndsAbortedNamingIt) {
  const std::string db = dir_->File("no-sampler.db");
  Pipeline p(db);
  p.sampler.reset();
  Designer::Options options;
  options.config = p.Config("s");
  options.fingerprint = p.fingerprint;
  options.report_after_ms = 200;
  options.deadline_ms = 600;
  Designer designer(p.transport, *p.domain, *p.backend, options);
  designer.Start();
  const Designer::Summary s = designer.Wait(20000);
  EXPECT_FALSE(s.completed);
  EXPECT_NE(s.error.find("belief sampler"), std::string::npos) << s.error;
  const auto session = SessionStore::Open(db).LoadSession("s");
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->status, SessionStatus::kAborted);
  EXPECT_NE(session->end_detail.find("belief sampler"), std::string::npos) << session->end_detail;
}

// A person who leaves (here: end of input at the terminal) is not waited for:
// the collector withdraws the answer and the session ends aborted at once,
// with the reason, long before the deadline.
TEST_F(ProtocolTest, APersonLeavingAbortsTheSessionAtOnce) {
  const std::string db = dir_->File("person-left.db");
  Pipeline p(db);
  std::istringstream no_input("");
  std::ostringstream shown;
  PreferenceCollector::Options person;
  person.mode = PreferenceCollector::Options::Mode::kTerminal;
  person.in = &no_input;
  person.out = &shown;
  p.collector = std::make_unique<PreferenceCollector>(p.transport, person);
  SessionFlags flags;
  flags.rounds = 3;
  flags.session_id = "s";
  flags.user = "terminal";
  flags.evaluations = 8;
  Designer::Options options;
  options.config = SessionConfigFromFlags(flags, p.domain_config, *p.domain);
  options.fingerprint = p.fingerprint;
  options.deadline_ms = 60000;
  Designer designer(p.transport, *p.domain, *p.backend, options);
  const auto start = std::chrono::steady_clock::now();
  designer.Start();
  const Designer::Summary s = designer.Wait(20000);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(s.completed);
  EXPECT_LT(seconds, 10.0) << "the designer waited for its deadline";
  EXPECT_NE(s.error.find("the participant left at round 1"), std::string::npos) << s.error;
  const auto session = SessionStore::Open(db).LoadSession("s");
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->status, SessionStatus::kAborted);
  EXPECT_NE(session->end_detail.find("end of input at the terminal"), std::string::npos)
      << session->end_detail;
  EXPECT_TRUE(SessionStore::Open(db).LoadRounds("s").empty());
}

}  // namespace
}  // namespace cred
