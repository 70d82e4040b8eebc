#include "common/session_store.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/check.h"
#include "common/testing/temp_dir.h"

namespace cred {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class TempDir : public testing::TempDir {
 public:
  TempDir() : testing::TempDir("cred_store_test") {}
};

SessionRecord Session(const std::string& id = "s1") {
  SessionRecord s;
  s.id = id;
  s.domain = "navigation";
  s.method = "CRED";
  s.seed = 0xFEDCBA9876543210ull;  // above INT64_MAX: stored as its bit pattern
  s.config_json = R"({"rounds": 3,  "beta": 1.0})";
  s.feature_names = {"length", "paved", "grass"};
  s.theta_dim = 2;
  s.num_rounds = 3;
  s.true_w = Eigen::Vector3d(-0.5, -0.1, -0.86);
  s.started_utime = 1000;
  return s;
}

Trajectory MakeTrajectory(int round, double offset) {
  Trajectory t;
  t.features = Eigen::Vector3d(0.1 * round + offset, 1.0 / 3.0, -offset);
  for (int i = 0; i < 5; ++i) t.path.emplace_back(i + offset, 2.0 * i - round);
  t.states = {int64_t{5'000'000'000} + round, 7, -3};
  t.reached_goal = offset < 0.5;
  t.note = t.reached_goal ? "" : "horizon reached";
  return t;
}

RoundRecord Round(int round, const std::string& session = "s1") {
  RoundRecord r;
  r.session_id = session;
  r.round = round;
  r.method = "CRED";
  r.theta = Eigen::Vector2d(0.25 * round, 1.0 / 7.0);
  r.a = MakeTrajectory(round, 0.0);
  r.b = MakeTrajectory(round, 0.75);
  r.info_gain = 0.6931 / (round + 1);
  r.answer = round % 2 == 0 ? 1 : -1;
  r.belief_mean = Eigen::Vector3d(-0.3, 0.01 * round, 0.2);
  if (round % 3 != 0) r.accuracy = 0.5 + 0.01 * (round % 50);  // a correlation, for any round
  r.wall_ms = 1500.5 + round;
  r.generation_ms = 900.25;
  r.environments_evaluated = 30;
  r.utime = 2000 + round;
  return r;
}

std::vector<RawMessage> Messages(int round, int count, size_t bytes = 64,
                                 const std::string& session = "s1") {
  std::vector<RawMessage> messages;
  for (int i = 0; i < count; ++i) {
    RawMessage m;
    m.session_id = session;
    m.round = round;
    m.channel = i == count - 1 ? "CRED_ROUND" : "CRED_PLAN_RESULT";
    m.utime = 3000 + 10 * round + i;
    m.bytes.assign(bytes, static_cast<uint8_t>(i));
    m.bytes[0] = static_cast<uint8_t>(round);
    m.bytes[1] = static_cast<uint8_t>(round >> 8);
    messages.push_back(std::move(m));
  }
  return messages;
}

void ExpectSameTrajectory(const Trajectory& a, const Trajectory& b) {
  EXPECT_EQ(a.features, b.features);
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.states, b.states);
  EXPECT_EQ(a.reached_goal, b.reached_goal);
  EXPECT_EQ(a.note, b.note);
}

void ExpectSameRound(const RoundRecord& a, const RoundRecord& b) {
  EXPECT_EQ(a.session_id, b.session_id);
  EXPECT_EQ(a.round, b.round);
  EXPECT_EQ(a.method, b.method);
  EXPECT_EQ(a.theta, b.theta);
  ExpectSameTrajectory(a.a, b.a);
  ExpectSameTrajectory(a.b, b.b);
  EXPECT_EQ(a.info_gain, b.info_gain);
  EXPECT_EQ(a.answer, b.answer);
  EXPECT_EQ(a.belief_mean, b.belief_mean);
  EXPECT_EQ(a.accuracy, b.accuracy);
  EXPECT_EQ(a.wall_ms, b.wall_ms);
  EXPECT_EQ(a.generation_ms, b.generation_ms);
  EXPECT_EQ(a.environments_evaluated, b.environments_evaluated);
  EXPECT_EQ(a.utime, b.utime);
}

// Runs one SQL query on the file directly and returns the first column of
// the first row as text.
std::string QueryText(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK) << sql;
  std::string result;
  if (sqlite3_step(stmt) == SQLITE_ROW && sqlite3_column_text(stmt, 0) != nullptr) {
    result = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return result;
}

class SessionStoreTest : public ::testing::Test {
 protected:
  std::string Path() const { return dir_.File("cred.db"); }
  TempDir dir_;
};

TEST_F(SessionStoreTest, OpenCreatesTheSchemaInWalMode) {
  {
    SessionStore store = SessionStore::Open(Path());
    EXPECT_EQ(store.path(), Path());
    EXPECT_EQ(store.CheckIntegrity(), "ok");
  }
  EXPECT_EQ(QueryText(Path(), "PRAGMA journal_mode"), "wal");  // WAL persists in the file
  EXPECT_EQ(QueryText(Path(), "SELECT version FROM schema_version"),
            std::to_string(SessionStore::kSchemaVersion));
  for (const char* table : {"sessions", "rounds", "messages"}) {
    EXPECT_EQ(QueryText(Path(), std::string("SELECT name FROM sqlite_master WHERE name = '") +
                                    table + "'"),
              table);
  }
  // Opening again keeps the schema and the data.
  SessionStore::Open(Path()).UpsertSession(Session());
  EXPECT_TRUE(SessionStore::Open(Path()).LoadSession("s1").has_value());
}

// A file written by schema version 1 (statuses running, completed, aborted
// only) opens, keeps its sessions and rounds, and takes the new statuses.
TEST_F(SessionStoreTest, VersionOneFilesAreMigratedOnOpen) {
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(Path().c_str(), &db), SQLITE_OK);
    const char* v1 = R"sql(
      CREATE TABLE schema_version (version INTEGER NOT NULL);
      INSERT INTO schema_version VALUES (1);
      CREATE TABLE sessions (id TEXT PRIMARY KEY, placeholder INTEGER NOT NULL CHECK (placeholder IN (0, 1)),
        domain TEXT NOT NULL, method TEXT NOT NULL, seed INTEGER NOT NULL, config TEXT NOT NULL,
        feature_names TEXT NOT NULL, theta_dim INTEGER NOT NULL, num_rounds INTEGER NOT NULL,
        true_w TEXT, started_utime INTEGER NOT NULL, finished_utime INTEGER,
        status TEXT NOT NULL CHECK (status IN ('running', 'completed', 'aborted')),
        rounds_completed INTEGER, end_detail TEXT NOT NULL DEFAULT '');
      INSERT INTO sessions VALUES ('old', 0, 'navigation', 'CRED', 1, '{}', '["a","b"]', 2, 3,
        NULL, 100, NULL, 'running', NULL, '');)sql";
    char* error = nullptr;
    ASSERT_EQ(sqlite3_exec(db, v1, nullptr, nullptr, &error), SQLITE_OK) << error;
    sqlite3_close(db);
  }
  SessionStore store = SessionStore::Open(Path());
  EXPECT_EQ(QueryText(Path(), "SELECT version FROM schema_version"), "4");
  const auto old = store.LoadSession("old");
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(old->feature_names, (std::vector<std::string>{"a", "b"}));
  store.FinishSession("old", SessionStatus::kInterrupted, 200, 1, "interrupted by SIGINT");
  EXPECT_EQ(store.LoadSession("old")->status, SessionStatus::kInterrupted);
  EXPECT_EQ(store.CheckIntegrity(), "ok");
}

// Version 2 rounds have no response time or answer source: they migrate
// with neither, and new rounds store both.
TEST_F(SessionStoreTest, VersionTwoFilesGainResponseTimesOnOpen) {
  {
    SessionStore store = SessionStore::Open(Path());
    store.UpsertSession(Session());
    store.CommitRound(Round(0), {});
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(Path().c_str(), &db), SQLITE_OK);
    const char* to_v2 = R"sql(
      ALTER TABLE rounds DROP COLUMN trajectory_accuracy;
      ALTER TABLE rounds DROP COLUMN distinct_candidates;
      ALTER TABLE rounds DROP COLUMN response_ms;
      ALTER TABLE rounds DROP COLUMN answer_source;
      UPDATE schema_version SET version = 2;)sql";
    char* error = nullptr;
    ASSERT_EQ(sqlite3_exec(db, to_v2, nullptr, nullptr, &error), SQLITE_OK) << error;
    sqlite3_close(db);
  }
  SessionStore store = SessionStore::Open(Path());
  EXPECT_EQ(QueryText(Path(), "SELECT version FROM schema_version"), "4");
  RoundRecord answered = Round(1);
  answered.response_ms = 1234.5;
  answered.answer_source = "web";
  store.CommitRound(answered, {});
  const auto rounds = store.LoadRounds("s1");
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_FALSE(rounds[0].response_ms.has_value());
  EXPECT_EQ(rounds[0].answer_source, "");
  ASSERT_TRUE(rounds[1].response_ms.has_value());
  EXPECT_DOUBLE_EQ(*rounds[1].response_ms, 1234.5);
  EXPECT_EQ(rounds[1].answer_source, "web");
  EXPECT_EQ(store.CheckIntegrity(), "ok");
}

// Version 3 rounds have no trajectory accuracy or distinct-candidate count:
// they migrate with neither, and new rounds store both.
TEST_F(SessionStoreTest, VersionThreeFilesGainTrajectoryAccuracyOnOpen) {
  {
    SessionStore store = SessionStore::Open(Path());
    store.UpsertSession(Session());
    store.CommitRound(Round(0), {});
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(Path().c_str(), &db), SQLITE_OK);
    const char* to_v3 = R"sql(
      ALTER TABLE rounds DROP COLUMN trajectory_accuracy;
      ALTER TABLE rounds DROP COLUMN distinct_candidates;
      UPDATE schema_version SET version = 3;)sql";
    char* error = nullptr;
    ASSERT_EQ(sqlite3_exec(db, to_v3, nullptr, nullptr, &error), SQLITE_OK) << error;
    sqlite3_close(db);
  }
  SessionStore store = SessionStore::Open(Path());
  EXPECT_EQ(QueryText(Path(), "SELECT version FROM schema_version"), "4");
  RoundRecord scored = Round(1);
  scored.trajectory_accuracy = -0.25;
  scored.distinct_candidates = 7;
  store.CommitRound(scored, {});
  const auto rounds = store.LoadRounds("s1");
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_FALSE(rounds[0].trajectory_accuracy.has_value());
  EXPECT_FALSE(rounds[0].distinct_candidates.has_value());
  ASSERT_TRUE(rounds[1].trajectory_accuracy.has_value());
  EXPECT_DOUBLE_EQ(*rounds[1].trajectory_accuracy, -0.25);
  EXPECT_EQ(rounds[1].distinct_candidates, 7);
  scored.trajectory_accuracy = 2.0;
  scored.round = 2;
  EXPECT_THROW(store.CommitRound(scored, {}), InvalidArgument);
  EXPECT_EQ(store.CheckIntegrity(), "ok");
}

TEST_F(SessionStoreTest, InterruptedAndAbortedSessionsReopenCompletedOnesDoNot) {
  SessionStore store = SessionStore::Open(Path());
  store.UpsertSession(Session());
  EXPECT_FALSE(store.ReopenSession("s1"));  // running
  store.FinishSession("s1", SessionStatus::kInterrupted, 9, 0, "SIGINT");
  EXPECT_TRUE(store.ReopenSession("s1"));
  const auto reopened = store.LoadSession("s1");
  EXPECT_EQ(reopened->status, SessionStatus::kRunning);
  EXPECT_FALSE(reopened->finished_utime.has_value());
  EXPECT_EQ(reopened->end_detail, "");
  store.FinishSession("s1", SessionStatus::kAborted, 9, 0, "no belief");
  EXPECT_TRUE(store.ReopenSession("s1"));
  store.FinishSession("s1", SessionStatus::kCompleted, 9, 3, "");
  EXPECT_FALSE(store.ReopenSession("s1"));
  EXPECT_EQ(store.LoadSession("s1")->status, SessionStatus::kCompleted);
  store.FinishSession("s1", SessionStatus::kIncomplete, 9, 2, "missing rounds: 3");
  EXPECT_EQ(store.LoadSession("s1")->status, SessionStatus::kIncomplete);
  EXPECT_EQ(store.CountRounds("s1"), 0);
  EXPECT_TRUE(store.RoundNumbers("s1").empty());
}

TEST_F(SessionStoreTest, OpenFailuresNameThePath) {
  const auto expect_error_naming = [](const std::string& path) {
    try {
      SessionStore::Open(path);
      ADD_FAILURE() << "expected StoreError for " << path;
    } catch (const StoreError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect_error_naming(dir_.File(""));                           // a directory
  expect_error_naming(dir_.File("no/such/dir/cred.db"));        // missing parent
  const std::string text = dir_.File("notes.txt");
  std::ofstream(text) << "this is not a database, just some text that is long enough\n";
  expect_error_naming(text);

  SessionStore::Open(Path());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(Path().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE schema_version SET version = 99", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  try {
    SessionStore::Open(Path());
    ADD_FAILURE() << "expected a schema version error";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 99"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SessionStore::Open(""), InvalidArgument);
}

TEST_F(SessionStoreTest, SessionRoundTrip) {
  SessionStore store = SessionStore::Open(Path());
  SessionRecord second = Session("s0");
  second.true_w.reset();
  second.started_utime = 500;
  store.UpsertSession(Session());
  store.UpsertSession(second);
  const auto loaded = store.LoadSession("s1");
  ASSERT_TRUE(loaded);
  EXPECT_FALSE(loaded->placeholder);
  EXPECT_EQ(loaded->domain, "navigation");
  EXPECT_EQ(loaded->method, "CRED");
  EXPECT_EQ(loaded->seed, 0xFEDCBA9876543210ull);
  EXPECT_EQ(nlohmann::json::parse(loaded->config_json),
            nlohmann::json::parse(Session().config_json));
  EXPECT_EQ(loaded->feature_names, Session().feature_names);
  EXPECT_EQ(loaded->theta_dim, 2);
  EXPECT_EQ(loaded->num_rounds, 3);
  ASSERT_TRUE(loaded->true_w);
  EXPECT_EQ(*loaded->true_w, *Session().true_w);
  EXPECT_EQ(loaded->status, SessionStatus::kRunning);
  EXPECT_FALSE(loaded->finished_utime);
  EXPECT_FALSE(store.LoadSession("s0")->true_w);
  EXPECT_FALSE(store.LoadSession("nope"));

  const auto all = store.ListSessions();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].id, "s0");  // oldest first
  EXPECT_EQ(all[1].id, "s1");

  store.FinishSession("s1", SessionStatus::kCompleted, 9999, 3, "all rounds done");
  const auto finished = store.LoadSession("s1");
  EXPECT_EQ(finished->status, SessionStatus::kCompleted);
  EXPECT_EQ(finished->finished_utime, 9999);
  EXPECT_EQ(finished->rounds_completed, 3);
  EXPECT_EQ(finished->end_detail, "all rounds done");
  // Hearing SESSION_START again changes nothing.
  store.UpsertSession(Session());
  EXPECT_EQ(store.LoadSession("s1")->status, SessionStatus::kCompleted);
  EXPECT_THROW(store.FinishSession("nope", SessionStatus::kAborted, 1, 0, ""), StoreError);
  EXPECT_THROW(store.FinishSession("s1", SessionStatus::kRunning, 1, 0, ""), InvalidArgument);
}

TEST_F(SessionStoreTest, SessionWithTheSameIdAndOtherContentIsAConflict) {
  SessionStore store = SessionStore::Open(Path());
  store.UpsertSession(Session());
  SessionRecord other = Session();
  other.seed = 1;
  EXPECT_THROW(store.UpsertSession(other), StoreConflict);
  other = Session();
  other.config_json = R"({"rounds": 4})";
  EXPECT_THROW(store.UpsertSession(other), StoreConflict);
  // Formatting of the same configuration does not matter.
  other.config_json = "{\"beta\":1.0,\n \"rounds\":3}";
  EXPECT_NO_THROW(store.UpsertSession(other));
  EXPECT_EQ(store.LoadSession("s1")->seed, Session().seed);
}

TEST_F(SessionStoreTest, RoundsAndMessagesRoundTrip) {
  SessionStore store = SessionStore::Open(Path());
  store.UpsertSession(Session());
  for (int r = 0; r < 3; ++r) {
    const auto summary = store.CommitRound(Round(r), Messages(r, 4));
    EXPECT_TRUE(summary.round_inserted);
    EXPECT_EQ(summary.messages_inserted, 4);
    EXPECT_EQ(summary.messages_duplicate, 0);
  }
  const auto rounds = store.LoadRounds("s1");
  ASSERT_EQ(rounds.size(), 3u);
  for (int r = 0; r < 3; ++r) ExpectSameRound(rounds[r], Round(r));
  ExpectSameRound(*store.LoadRound("s1", 1), Round(1));
  ExpectSameRound(*store.LastRound("s1"), Round(2));
  EXPECT_EQ(store.RoundNumbers("s1"), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(store.CountRounds("s1"), 3);
  EXPECT_FALSE(store.LoadRound("s1", 7));
  EXPECT_FALSE(store.LastRound("other"));

  const auto messages = store.LoadMessages("s1");
  ASSERT_EQ(messages.size(), 12u);
  for (int r = 0; r < 3; ++r) {
    const auto expected = Messages(r, 4);
    for (int i = 0; i < 4; ++i) {
      const RawMessage& m = messages[4 * r + i];
      EXPECT_EQ(m.session_id, "s1");
      EXPECT_EQ(m.round, r);
      EXPECT_EQ(m.channel, expected[i].channel);
      EXPECT_EQ(m.utime, expected[i].utime);
      EXPECT_EQ(m.bytes, expected[i].bytes);
    }
  }
}

TEST_F(SessionStoreTest, RoundStoredAgainWithIdenticalContentIsANoOp) {
  SessionStore store = SessionStore::Open(Path());
  store.UpsertSession(Session());
  store.CommitRound(Round(0), Messages(0, 3));
  const auto again = store.CommitRound(Round(0), Messages(0, 3));
  EXPECT_FALSE(again.round_inserted);
  EXPECT_EQ(again.messages_inserted, 0);
  EXPECT_EQ(again.messages_duplicate, 3);
  EXPECT_EQ(store.LoadRounds("s1").size(), 1u);
  EXPECT_EQ(store.LoadMessages("s1").size(), 3u);
  // Re-announced later: the same round; the first utime stays.
  RoundRecord later = Round(0);
  later.utime += 1'000'000;
  EXPECT_FALSE(store.CommitRound(later, {}).round_inserted);
  EXPECT_EQ(store.LoadRound("s1", 0)->utime, Round(0).utime);
  // A message heard for the first time is still kept.
  auto more = Messages(0, 3);
  more.push_back(Messages(0, 5)[3]);
  EXPECT_EQ(store.CommitRound(Round(0), more).messages_inserted, 1);
  EXPECT_EQ(store.LoadMessages("s1").size(), 4u);
}

TEST_F(SessionStoreTest, RoundStoredWithoutTrajectoriesGainsThemOnceOnly) {
  SessionStore store = SessionStore::Open(Path());
  store.UpsertSession(Session());
  RoundRecord bare = Round(1);
  for (Trajectory* t : {&bare.a, &bare.b}) {
    t->path.clear();
    t->states.clear();
    t->note = "trajectory not recorded";
  }
  EXPECT_TRUE(store.CommitRound(bare, {}).round_inserted);
  EXPECT_FALSE(store.CommitRound(bare, {}).trajectories_filled);  // the same again: a no-op
  const SessionStore::CommitSummary filled = store.CommitRound(Round(1), {});
  EXPECT_FALSE(filled.round_inserted);
  EXPECT_TRUE(filled.trajectories_filled);
  ExpectSameRound(*store.LoadRound("s1", 1), Round(1));
  // Stored with its trajectories, other ones are a conflict, and so is a
  // bare round that differs elsewhere.
  RoundRecord other = Round(1);
  other.a.path[0].x() += 1.0;
  EXPECT_THROW(store.CommitRound(other, {}), StoreConflict);
  RoundRecord bare2 = bare;
  bare2.round = 2;
  store.CommitRound(bare2, {});
  RoundRecord answer = Round(2);
  answer.answer = -answer.answer;
  EXPECT_THROW(store.CommitRound(answer, {}), StoreConflict);
  EXPECT_TRUE(store.LoadRound("s1", 2)->a.path.empty());
}

TEST_F(SessionStoreTest, ConflictingRoundIsRejectedAndChangesNothing) {
  SessionStore store = SessionStore::Open(Path());
  store.UpsertSession(Session());
  store.CommitRound(Round(0), Messages(0, 2));
  RoundRecord flipped = Round(0);
  flipped.answer = -flipped.answer;
  auto raw = Messages(0, 2);
  raw.push_back(Messages(0, 4, 100)[2]);  // a new message in the rejected commit
  try {
    store.CommitRound(flipped, raw);
    FAIL() << "expected StoreConflict";
  } catch (const StoreConflict& e) {
    EXPECT_NE(std::string(e.what()).find("answer"), std::string::npos) << e.what();
  }
  RoundRecord moved = Round(0);
  moved.b.path[2].x() += 1e-9;
  EXPECT_THROW(store.CommitRound(moved, {}), StoreConflict);
  ExpectSameRound(*store.LoadRound("s1", 0), Round(0));
  EXPECT_EQ(store.LoadMessages("s1").size(), 2u);
  EXPECT_EQ(store.CheckIntegrity(), "ok");
}

TEST_F(SessionStoreTest, InvalidRoundsAreRejectedBeforeTouchingTheDatabase) {
  SessionStore store = SessionStore::Open(Path());
  store.UpsertSession(Session());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<RoundRecord> bad(9, Round(0));
  bad[0].theta[1] = nan;
  bad[1].a.features[0] = std::numeric_limits<double>::infinity();
  bad[2].b.features = Eigen::Vector2d(0, 0);           // A and B disagree
  bad[3].belief_mean = Eigen::Vector4d::Zero();        // mean vs features
  bad[4].answer = 0;
  bad[5].accuracy = 1.5;
  bad[6].wall_ms = -1;
  bad[7].a.path[0].y() = nan;
  bad[8].theta = Eigen::Vector3d::Zero();              // the session's θ is 2-D
  for (size_t i = 0; i < bad.size(); ++i) {
    EXPECT_THROW(store.CommitRound(bad[i], Messages(0, 1)), InvalidArgument) << "case " << i;
  }
  RoundRecord four = Round(0);  // 4 features, the session has 3
  four.a.features = four.b.features = four.belief_mean = Eigen::Vector4d::Zero();
  EXPECT_THROW(store.CommitRound(four, {}), InvalidArgument);
  EXPECT_THROW(store.CommitRound(Round(0), Messages(0, 1, 64, "s2")), InvalidArgument);
  EXPECT_THROW(store.CommitRound(Round(0, "unknown"), {}), StoreError);
  EXPECT_TRUE(store.LoadRounds("s1").empty());
  EXPECT_TRUE(store.LoadMessages("s1").empty());

  SessionRecord bad_session = Session("s3");
  bad_session.config_json = "{not json";
  EXPECT_THROW(store.UpsertSession(bad_session), InvalidArgument);
  bad_session = Session("s3");
  bad_session.true_w = Eigen::Vector2d(1, 0);
  EXPECT_THROW(store.UpsertSession(bad_session), InvalidArgument);
  bad_session = Session("s3");
  bad_session.feature_names = {"a", "a", "b"};
  EXPECT_THROW(store.UpsertSession(bad_session), InvalidArgument);
  EXPECT_FALSE(store.LoadSession("s3"));
}

TEST_F(SessionStoreTest, PlaceholderSessionIsFilledInLater) {
  SessionStore store = SessionStore::Open(Path());
  SessionRecord placeholder;
  placeholder.id = "s1";
  placeholder.placeholder = true;
  placeholder.method = "CRED";
  placeholder.started_utime = 2001;
  store.UpsertSession(placeholder);
  store.CommitRound(Round(1), Messages(1, 2));
  // Rounds of a placeholder must agree with each other.
  RoundRecord four = Round(2);
  four.a.features = four.b.features = four.belief_mean = Eigen::Vector4d::Zero();
  EXPECT_THROW(store.CommitRound(four, {}), InvalidArgument);
  store.FinishSession("s1", SessionStatus::kCompleted, 5000, 3, "");
  EXPECT_TRUE(store.LoadSession("s1")->placeholder);

  SessionRecord wrong = Session();
  wrong.feature_names.push_back("asphalt");
  wrong.true_w.reset();
  EXPECT_THROW(store.UpsertSession(wrong), StoreConflict);

  store.UpsertSession(Session());
  const auto filled = store.LoadSession("s1");
  EXPECT_FALSE(filled->placeholder);
  EXPECT_EQ(filled->domain, "navigation");
  EXPECT_EQ(filled->feature_names, Session().feature_names);
  EXPECT_EQ(filled->status, SessionStatus::kCompleted);  // its end was heard already
  EXPECT_EQ(filled->finished_utime, 5000);
  store.UpsertSession(placeholder);  // a placeholder never overwrites
  EXPECT_EQ(store.LoadSession("s1")->domain, "navigation");
  ExpectSameRound(*store.LoadRound("s1", 1), Round(1));
}

TEST_F(SessionStoreTest, MessagesOutsideRoundsAndSessions) {
  SessionStore store = SessionStore::Open(Path());
  RawMessage heartbeat;
  heartbeat.channel = "CRED_HEARTBEAT";
  heartbeat.utime = 77;
  heartbeat.bytes = {1, 2, 3};
  auto late = Messages(4, 1);
  const auto summary = store.AppendMessages({heartbeat, late[0], heartbeat});
  EXPECT_EQ(summary.messages_inserted, 2);
  EXPECT_EQ(summary.messages_duplicate, 1);
  const auto unowned = store.LoadMessages("");
  ASSERT_EQ(unowned.size(), 1u);
  EXPECT_EQ(unowned[0].channel, "CRED_HEARTBEAT");
  EXPECT_FALSE(unowned[0].round);
  EXPECT_EQ(unowned[0].bytes, heartbeat.bytes);
  EXPECT_EQ(store.LoadMessages("s1").size(), 1u);
  heartbeat.bytes.clear();
  EXPECT_THROW(store.AppendMessages({heartbeat}), InvalidArgument);
}

TEST_F(SessionStoreTest, ReaderSeesCommittedRoundsWhileAWriterHasItOpen) {
  SessionStore writer = SessionStore::Open(Path());
  writer.UpsertSession(Session());
  writer.CommitRound(Round(0), Messages(0, 1));
  SessionStore reader = SessionStore::Open(Path());
  writer.CommitRound(Round(1), Messages(1, 1));
  EXPECT_EQ(reader.LoadRounds("s1").size(), 2u);
}

TEST_F(SessionStoreTest, ReadOnlyOpenReadsAndNeverWritesOrCreates) {
  // A missing file is an error naming it, and no file appears.
  const std::string missing = dir_.File("typo.db");
  try {
    SessionStore::OpenReadOnly(missing);
    ADD_FAILURE() << "expected StoreError for a missing file";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(missing));
  const std::string text = dir_.File("notes.txt");
  std::ofstream(text) << "this is not a database, just some text that is long enough\n";
  EXPECT_THROW(SessionStore::OpenReadOnly(text), StoreError);

  SessionStore writer = SessionStore::Open(Path());
  writer.UpsertSession(Session());
  writer.CommitRound(Round(0), Messages(0, 2));
  SessionStore reader = SessionStore::OpenReadOnly(Path());
  writer.CommitRound(Round(1), Messages(1, 1));  // a live writer's rounds are seen
  ASSERT_EQ(reader.LoadRounds("s1").size(), 2u);
  ExpectSameRound(reader.LoadRounds("s1")[1], Round(1));
  EXPECT_EQ(reader.LoadMessages("s1").size(), 3u);
  EXPECT_THROW(reader.UpsertSession(Session("s2")), StoreError);
  EXPECT_THROW(reader.CommitRound(Round(2), {}), StoreError);
  EXPECT_EQ(writer.CountRounds("s1"), 2);
  EXPECT_FALSE(writer.LoadSession("s2").has_value());

  // Another schema version is refused, not migrated.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(Path().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE schema_version SET version = 3", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  try {
    SessionStore::OpenReadOnly(Path());
    ADD_FAILURE() << "expected a schema version error";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 3"), std::string::npos) << e.what();
  }
  EXPECT_EQ(QueryText(Path(), "SELECT version FROM schema_version"), "3");
}

// A writer SIGKILLed at arbitrary points while committing rounds (each with
// several large messages) leaves a database whose every round is complete.
TEST(SessionStoreCrashTest, KilledWriterLeavesOnlyCompleteRounds) {
  TempDir dir;
  const std::string path = dir.File("crash.db");
  SessionStore::Open(path).UpsertSession(Session());
  constexpr int kMessagesPerRound = 5;
  constexpr size_t kMessageBytes = 30000;
  int expected_min_rounds = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto last = SessionStore::Open(path).LastRound("s1");
    const int first_round = last ? last->round + 1 : 0;
    int ready[2];
    ASSERT_EQ(pipe(ready), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      close(ready[0]);
      try {
        SessionStore store = SessionStore::Open(path);
        for (int r = first_round;; ++r) {
          store.CommitRound(Round(r), Messages(r, kMessagesPerRound, kMessageBytes));
          if (r == first_round + 10) {
            if (write(ready[1], "x", 1) != 1) _exit(3);
          }
        }
      } catch (const std::exception& e) {
        // Said here, since the parent only sees the exit status.
        std::fprintf(stderr, "the writer failed: %s\n", e.what());
        _exit(2);
      } catch (...) {
        _exit(2);
      }
    }
    close(ready[1]);
    char byte = 0;
    ASSERT_EQ(read(ready[0], &byte, 1), 1) << "the writer died before committing 11 rounds";
    close(ready[0]);
    usleep(static_cast<useconds_t>(1000 + 7919 * attempt % 20000));
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "the writer exited by itself (status " << status << ")";
    expected_min_rounds = first_round + 11;

    SessionStore store = SessionStore::Open(path);
    EXPECT_EQ(store.CheckIntegrity(), "ok");
    const auto rounds = store.LoadRounds("s1");  // every row parses
    ASSERT_GE(static_cast<int>(rounds.size()), expected_min_rounds);
    for (size_t r = 0; r < rounds.size(); ++r) {
      ASSERT_EQ(rounds[r].round, static_cast<int>(r)) << "rounds are not contiguous";
      ExpectSameRound(rounds[r], Round(static_cast<int>(r)));
    }
    std::map<int, int> per_round;
    for (const RawMessage& m : store.LoadMessages("s1")) {
      ASSERT_TRUE(m.round);
      ASSERT_LT(*m.round, static_cast<int>(rounds.size())) << "a message of an uncommitted round";
      ASSERT_EQ(m.bytes, Messages(*m.round, kMessagesPerRound, kMessageBytes)[per_round[*m.round]].bytes);
      ++per_round[*m.round];
    }
    for (size_t r = 0; r < rounds.size(); ++r) {
      EXPECT_EQ(per_round[static_cast<int>(r)], kMessagesPerRound) << "round " << r;
    }
  }
}

}  // namespace
}  // namespace cred
