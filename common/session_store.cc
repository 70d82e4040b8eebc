#include "common/session_store.h"

#include <sqlite3.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>
#include <variant>

#include "common/check.h"
#include "common/sqlite_statement.h"

namespace cred {

namespace {

using json = nlohmann::json;
using sqlite::Exec;
using sqlite::Fail;
using sqlite::Statement;
using sqlite::Transaction;
using sqlite::Value;

// The sessions table's columns (schema version 2: 'interrupted' and
// 'incomplete' joined the statuses).
constexpr const char* kSessionsColumns = R"sql( (
  id TEXT PRIMARY KEY,
  placeholder INTEGER NOT NULL CHECK (placeholder IN (0, 1)),
  domain TEXT NOT NULL,
  method TEXT NOT NULL,
  seed INTEGER NOT NULL,
  config TEXT NOT NULL,
  feature_names TEXT NOT NULL,
  theta_dim INTEGER NOT NULL,
  num_rounds INTEGER NOT NULL,
  true_w TEXT,
  started_utime INTEGER NOT NULL,
  finished_utime INTEGER,
  status TEXT NOT NULL CHECK (status IN ('running', 'completed', 'aborted', 'interrupted',
                                         'incomplete')),
  rounds_completed INTEGER,
  end_detail TEXT NOT NULL DEFAULT ''
);)sql";

constexpr const char* kSchemaHead = R"sql(
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS sessions)sql";

constexpr const char* kSchemaTail = R"sql(
CREATE TABLE IF NOT EXISTS rounds (
  session_id TEXT NOT NULL REFERENCES sessions(id),
  round INTEGER NOT NULL CHECK (round >= 0),
  method TEXT NOT NULL,
  theta TEXT NOT NULL,
  features_a TEXT NOT NULL,
  features_b TEXT NOT NULL,
  trajectory_a TEXT NOT NULL,
  trajectory_b TEXT NOT NULL,
  info_gain REAL NOT NULL,
  answer INTEGER NOT NULL CHECK (answer IN (-1, 1)),
  belief_mean TEXT NOT NULL,
  accuracy REAL,
  wall_ms REAL NOT NULL,
  generation_ms REAL NOT NULL,
  environments_evaluated INTEGER NOT NULL,
  utime INTEGER NOT NULL,
  response_ms REAL,
  answer_source TEXT,
  trajectory_accuracy REAL,
  distinct_candidates INTEGER,
  PRIMARY KEY (session_id, round)
);
CREATE TABLE IF NOT EXISTS messages (
  id INTEGER PRIMARY KEY,
  session_id TEXT,
  round INTEGER,
  channel TEXT NOT NULL,
  utime INTEGER NOT NULL,
  digest INTEGER NOT NULL,
  bytes BLOB NOT NULL
);
CREATE INDEX IF NOT EXISTS messages_by_digest ON messages (session_id, digest);
)sql";

constexpr const char* kRoundColumns =
    "session_id, round, method, theta, features_a, features_b, trajectory_a, trajectory_b, "
    "info_gain, answer, belief_mean, accuracy, wall_ms, generation_ms, environments_evaluated, "
    "response_ms, answer_source, trajectory_accuracy, distinct_candidates, utime";
// Names of kRoundColumns, for conflict messages.
const char* const kRoundColumnNames[] = {
    "session_id", "round",       "method",   "theta",   "features_a",    "features_b",
    "trajectory_a", "trajectory_b", "info_gain", "answer", "belief_mean", "accuracy",
    "wall_ms",    "generation_ms", "environments_evaluated", "response_ms", "answer_source",
    "trajectory_accuracy", "distinct_candidates", "utime"};

constexpr const char* kSessionColumns =
    "id, placeholder, domain, method, seed, config, feature_names, theta_dim, num_rounds, "
    "true_w, started_utime, finished_utime, status, rounds_completed, end_detail";
// Positions in kSessionColumns.
enum SessionColumn {
  kId, kPlaceholder, kDomain, kMethod, kSeed, kConfig, kFeatureNames, kThetaDim, kNumRounds,
  kTrueW, kStartedUtime, kFinishedUtime, kStatus, kRoundsCompleted, kEndDetail
};

// ------------------------------------------------------------------ encoding

json VectorJson(const Eigen::VectorXd& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

json TrajectoryJson(const Trajectory& t) {
  json path = json::array();
  for (const Eigen::Vector2d& p : t.path) path.push_back({p.x(), p.y()});
  return {{"path", std::move(path)},
          {"states", t.states},
          {"reached_goal", t.reached_goal},
          {"note", t.note}};
}

SessionStatus ParseStatus(const std::string& text) {
  for (SessionStatus s :
       {SessionStatus::kRunning, SessionStatus::kCompleted, SessionStatus::kAborted,
        SessionStatus::kInterrupted, SessionStatus::kIncomplete}) {
    if (SessionStatusName(s) == text) return s;
  }
  throw StoreError("unknown session status '" + text + "' in the database");
}

// A corrupt row is a StoreError naming what could not be read.
json ParseJson(const std::string& text, const std::string& what) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw StoreError("cannot read " + what + " from the database: " + e.what());
  }
}

Eigen::VectorXd ParseVector(const std::string& text, const std::string& what) {
  try {
    const auto values = ParseJson(text, what).get<std::vector<double>>();
    return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
  } catch (const json::exception& e) {
    throw StoreError("cannot read " + what + " from the database: " + e.what());
  }
}

Trajectory ParseTrajectory(const std::string& features, const std::string& text,
                           const std::string& what) {
  Trajectory t;
  t.features = ParseVector(features, what + " features");
  try {
    const json j = ParseJson(text, what);
    for (const json& p : j.at("path")) t.path.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
    t.states = j.at("states").get<std::vector<int64_t>>();
    t.reached_goal = j.at("reached_goal").get<bool>();
    t.note = j.at("note").get<std::string>();
  } catch (const json::exception& e) {
    throw StoreError("cannot read " + what + " from the database: " + e.what());
  }
  return t;
}

std::vector<Value> RoundValues(const RoundRecord& r) {
  return {r.session_id,
          int64_t{r.round},
          r.method,
          VectorJson(r.theta).dump(),
          VectorJson(r.a.features).dump(),
          VectorJson(r.b.features).dump(),
          TrajectoryJson(r.a).dump(),
          TrajectoryJson(r.b).dump(),
          r.info_gain,
          int64_t{r.answer},
          VectorJson(r.belief_mean).dump(),
          r.accuracy ? Value(*r.accuracy) : Value(std::monostate()),
          r.wall_ms,
          r.generation_ms,
          int64_t{r.environments_evaluated},
          r.response_ms ? Value(*r.response_ms) : Value(std::monostate()),
          r.answer_source.empty() ? Value(std::monostate()) : Value(r.answer_source),
          r.trajectory_accuracy ? Value(*r.trajectory_accuracy) : Value(std::monostate()),
          r.distinct_candidates ? Value(int64_t{*r.distinct_candidates}) : Value(std::monostate()),
          r.utime};
}

RoundRecord RoundFromRow(const Statement& s) {
  RoundRecord r;
  r.session_id = s.Text(0);
  r.round = static_cast<int>(s.Int(1));
  const std::string where = "round " + std::to_string(r.round) + " of session " + r.session_id;
  r.method = s.Text(2);
  r.theta = ParseVector(s.Text(3), where + " theta");
  r.a = ParseTrajectory(s.Text(4), s.Text(6), where + " trajectory A");
  r.b = ParseTrajectory(s.Text(5), s.Text(7), where + " trajectory B");
  r.info_gain = s.Real(8);
  r.answer = static_cast<int>(s.Int(9));
  r.belief_mean = ParseVector(s.Text(10), where + " belief mean");
  if (!s.IsNull(11)) r.accuracy = s.Real(11);
  r.wall_ms = s.Real(12);
  r.generation_ms = s.Real(13);
  r.environments_evaluated = static_cast<int>(s.Int(14));
  if (!s.IsNull(15)) r.response_ms = s.Real(15);
  if (!s.IsNull(16)) r.answer_source = s.Text(16);
  if (!s.IsNull(17)) r.trajectory_accuracy = s.Real(17);
  if (!s.IsNull(18)) r.distinct_candidates = static_cast<int>(s.Int(18));
  r.utime = s.Int(19);
  return r;
}

bool SameValue(const Value& a, const Value& b) {
  // REAL columns may hand integral values back as either type.
  auto number = [](const Value& v, double* out) {
    if (const auto* i = std::get_if<int64_t>(&v)) return *out = static_cast<double>(*i), true;
    if (const auto* d = std::get_if<double>(&v)) return *out = *d, true;
    return false;
  };
  double x, y;
  if (number(a, &x) && number(b, &y)) return x == y;
  return a == b;
}

// Canonical JSON text of the configuration (formatting does not matter).
std::string CanonicalConfig(const std::string& config_json) {
  try {
    return json::parse(config_json).dump();
  } catch (const json::exception& e) {
    CRED_CHECK_ARG(false, "the session's config is not valid JSON: " << e.what());
  }
  return {};
}

std::vector<Value> SessionValues(const SessionRecord& s) {
  return {s.id,
          int64_t{s.placeholder ? 1 : 0},
          s.domain,
          s.method,
          static_cast<int64_t>(s.seed),  // the uint64 bit pattern
          CanonicalConfig(s.config_json),
          json(s.feature_names).dump(),
          int64_t{s.theta_dim},
          int64_t{s.num_rounds},
          s.true_w ? Value(VectorJson(*s.true_w).dump()) : Value(std::monostate()),
          s.started_utime,
          s.finished_utime ? Value(*s.finished_utime) : Value(std::monostate()),
          SessionStatusName(s.status),
          s.rounds_completed ? Value(int64_t{*s.rounds_completed}) : Value(std::monostate()),
          s.end_detail};
}

SessionRecord SessionFromRow(const Statement& s) {
  SessionRecord r;
  r.id = s.Text(kId);
  r.placeholder = s.Int(kPlaceholder) != 0;
  r.domain = s.Text(kDomain);
  r.method = s.Text(kMethod);
  r.seed = static_cast<uint64_t>(s.Int(kSeed));
  r.config_json = s.Text(kConfig);
  try {
    r.feature_names = ParseJson(s.Text(kFeatureNames), "feature names of session " + r.id)
                          .get<std::vector<std::string>>();
  } catch (const json::exception& e) {
    throw StoreError("cannot read feature names of session " + r.id + ": " + e.what());
  }
  r.theta_dim = static_cast<int>(s.Int(kThetaDim));
  r.num_rounds = static_cast<int>(s.Int(kNumRounds));
  if (!s.IsNull(kTrueW)) r.true_w = ParseVector(s.Text(kTrueW), "true w of session " + r.id);
  r.started_utime = s.Int(kStartedUtime);
  if (!s.IsNull(kFinishedUtime)) r.finished_utime = s.Int(kFinishedUtime);
  r.status = ParseStatus(s.Text(kStatus));
  if (!s.IsNull(kRoundsCompleted)) r.rounds_completed = static_cast<int>(s.Int(kRoundsCompleted));
  r.end_detail = s.Text(kEndDetail);
  return r;
}

// ---------------------------------------------------------------- validation

void CheckFiniteVector(const Eigen::VectorXd& v, const std::string& what) {
  CRED_CHECK_ARG(v.allFinite(), what << " has a NaN or infinite entry");
}

void CheckFiniteNonNegative(double x, const std::string& what) {
  CRED_CHECK_ARG(std::isfinite(x) && x >= 0, what << " must be finite and >= 0, got " << x);
}

void ValidateTrajectory(const Trajectory& t, const std::string& what) {
  CRED_CHECK_ARG(t.features.size() > 0, what << " has no features");
  CheckFiniteVector(t.features, what + " features");
  for (const Eigen::Vector2d& p : t.path) {
    CRED_CHECK_ARG(p.allFinite(), what << " path has a NaN or infinite point");
  }
}

void ValidateSession(const SessionRecord& s) {
  CRED_CHECK_ARG(!s.id.empty(), "empty session id");
  CRED_CHECK_ARG(s.started_utime >= 0, "session " << s.id << ": negative started_utime");
  CRED_CHECK_ARG(s.theta_dim >= 0, "session " << s.id << ": negative theta_dim " << s.theta_dim);
  CRED_CHECK_ARG(s.num_rounds >= 0, "session " << s.id << ": negative num_rounds " << s.num_rounds);
  CanonicalConfig(s.config_json);
  std::set<std::string> names;
  for (const std::string& name : s.feature_names) {
    CRED_CHECK_ARG(!name.empty(), "session " << s.id << ": empty feature name");
    CRED_CHECK_ARG(names.insert(name).second,
                   "session " << s.id << ": feature name '" << name << "' appears twice");
  }
  if (s.true_w) {
    CRED_CHECK_ARG(s.true_w->size() == static_cast<Eigen::Index>(s.feature_names.size()),
                   "session " << s.id << ": true w has " << s.true_w->size() << " entries for "
                              << s.feature_names.size() << " features");
    CheckFiniteVector(*s.true_w, "session " + s.id + " true w");
  }
  if (!s.placeholder) {
    CRED_CHECK_ARG(!s.domain.empty(), "session " << s.id << ": empty domain");
    CRED_CHECK_ARG(!s.method.empty(), "session " << s.id << ": empty method");
    CRED_CHECK_ARG(!s.feature_names.empty(), "session " << s.id << ": no feature names");
  }
}

void ValidateRound(const RoundRecord& r) {
  CRED_CHECK_ARG(!r.session_id.empty(), "round " << r.round << ": empty session id");
  const std::string what = "round " + std::to_string(r.round) + " of session " + r.session_id;
  CRED_CHECK_ARG(r.round >= 0, what << ": negative round number");
  CRED_CHECK_ARG(!r.method.empty(), what << ": empty method");
  CheckFiniteVector(r.theta, what + " theta");
  ValidateTrajectory(r.a, what + " trajectory A");
  ValidateTrajectory(r.b, what + " trajectory B");
  CRED_CHECK_ARG(r.a.features.size() == r.b.features.size(),
                 what << ": trajectory A has " << r.a.features.size()
                      << " features, trajectory B " << r.b.features.size());
  CRED_CHECK_ARG(r.belief_mean.size() == r.a.features.size(),
                 what << ": belief mean has " << r.belief_mean.size() << " entries for "
                      << r.a.features.size() << " features");
  CheckFiniteVector(r.belief_mean, what + " belief mean");
  CRED_CHECK_ARG(std::isfinite(r.info_gain), what << ": information gain is " << r.info_gain);
  CRED_CHECK_ARG(r.answer == 1 || r.answer == -1,
                 what << ": answer must be +1 (A) or -1 (B), got " << r.answer);
  if (r.accuracy) {
    CRED_CHECK_ARG(std::isfinite(*r.accuracy) && std::abs(*r.accuracy) <= 1 + 1e-9,
                   what << ": accuracy (a correlation) must be in [-1, 1], got " << *r.accuracy);
  }
  CheckFiniteNonNegative(r.wall_ms, what + " wall_ms");
  CheckFiniteNonNegative(r.generation_ms, what + " generation_ms");
  CRED_CHECK_ARG(r.environments_evaluated >= 0, what << ": negative environments_evaluated");
  if (r.response_ms) CheckFiniteNonNegative(*r.response_ms, what + " response_ms");
  if (r.trajectory_accuracy) {
    CRED_CHECK_ARG(std::isfinite(*r.trajectory_accuracy) &&
                       std::abs(*r.trajectory_accuracy) <= 1.0 + 1e-9,
                   what << ": trajectory accuracy " << *r.trajectory_accuracy
                        << " is outside [-1, 1]");
  }
  if (r.distinct_candidates) {
    CRED_CHECK_ARG(*r.distinct_candidates >= 0, what << ": negative distinct_candidates");
  }
  CRED_CHECK_ARG(r.answer_source.size() <= 64, what << ": answer_source longer than 64 bytes");
  CRED_CHECK_ARG(r.utime >= 0, what << ": negative utime");
}

void ValidateMessage(const RawMessage& m) {
  CRED_CHECK_ARG(!m.channel.empty(), "raw message with an empty channel");
  CRED_CHECK_ARG(!m.bytes.empty(), "raw message on " << m.channel << " has no bytes");
  CRED_CHECK_ARG(!m.round || *m.round >= 0, "raw message on " << m.channel << ": negative round");
}

// FNV-1a: a cheap index key; equality is decided on the bytes themselves.
int64_t Digest(const std::vector<uint8_t>& bytes) {
  uint64_t h = 14695981039346656037ull;
  for (uint8_t b : bytes) h = (h ^ b) * 1099511628211ull;
  return static_cast<int64_t>(h);
}

Value NullableText(const std::string& s) { return s.empty() ? Value(std::monostate()) : Value(s); }

// Version 1 allowed only running, completed and aborted. SQLite cannot alter a
// CHECK constraint, so the sessions table is copied into one with the new
// constraint, with foreign keys off (the caller has not turned them on yet),
// so rounds keep referring to "sessions".
void MigrateFromVersion1(sqlite3* db, const std::string& path) {
  {
    Statement table(db, path,
                    "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = "
                    "'schema_version'");
    if (!table.Step() || table.Int(0) == 0) return;  // a new database
  }
  {
    Statement version(db, path, "SELECT version FROM schema_version");
    if (!version.Step() || version.Int(0) != 1) return;
  }
  Transaction transaction(db, path);
  Exec(db, path, (std::string("CREATE TABLE sessions_v2") + kSessionsColumns).c_str());
  Exec(db, path, "INSERT INTO sessions_v2 SELECT * FROM sessions");
  Exec(db, path, "DROP TABLE sessions");
  Exec(db, path, "ALTER TABLE sessions_v2 RENAME TO sessions");
  Exec(db, path, "UPDATE schema_version SET version = 2");
  transaction.Commit();
}

// Moves a file of schema version `from` to from + 1 by adding `columns` to
// rounds; rounds stored before have them NULL. Does nothing to a new database
// or one of another version.
void AddRoundColumns(sqlite3* db, const std::string& path, int from,
                     std::initializer_list<const char*> columns) {
  {
    Statement table(db, path,
                    "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = "
                    "'schema_version'");
    if (!table.Step() || table.Int(0) == 0) return;  // a new database
  }
  {
    Statement version(db, path, "SELECT version FROM schema_version");
    if (!version.Step() || version.Int(0) != from) return;
  }
  bool has_rounds = false;
  {
    Statement table(db, path,
                    "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'rounds'");
    has_rounds = table.Step() && table.Int(0) > 0;
  }
  Transaction transaction(db, path);
  if (has_rounds) {  // else the schema creates it with the columns
    for (const char* column : columns) {
      Exec(db, path, (std::string("ALTER TABLE rounds ADD COLUMN ") + column).c_str());
    }
  }
  Exec(db, path, ("UPDATE schema_version SET version = " + std::to_string(from + 1)).c_str());
  transaction.Commit();
}

// Version 3 adds the answerer's response time and source to rounds.
void MigrateFromVersion2(sqlite3* db, const std::string& path) {
  AddRoundColumns(db, path, 2, {"response_ms REAL", "answer_source TEXT"});
}

// Version 4 adds the trajectory accuracy and the count of distinct candidates.
void MigrateFromVersion3(sqlite3* db, const std::string& path) {
  AddRoundColumns(db, path, 3, {"trajectory_accuracy REAL", "distinct_candidates INTEGER"});
}

}  // namespace

std::string SessionStatusName(SessionStatus status) {
  switch (status) {
    case SessionStatus::kRunning: return "running";
    case SessionStatus::kCompleted: return "completed";
    case SessionStatus::kAborted: return "aborted";
    case SessionStatus::kInterrupted: return "interrupted";
    case SessionStatus::kIncomplete: return "incomplete";
  }
  return "unknown";
}

// --------------------------------------------------------------- SessionStore

SessionStore::SessionStore(std::string path, sqlite3* db)
    : path_(std::move(path)), db_(db), mutex_(std::make_unique<std::mutex>()) {}

SessionStore::SessionStore(SessionStore&& other) noexcept
    : path_(std::move(other.path_)), db_(std::exchange(other.db_, nullptr)),
      mutex_(std::move(other.mutex_)) {}

SessionStore& SessionStore::operator=(SessionStore&& other) noexcept {
  if (this != &other) {
    if (db_ != nullptr) sqlite3_close_v2(db_);
    path_ = std::move(other.path_);
    db_ = std::exchange(other.db_, nullptr);
    mutex_ = std::move(other.mutex_);
  }
  return *this;
}

SessionStore::~SessionStore() {
  if (db_ != nullptr) sqlite3_close_v2(db_);
}

SessionStore SessionStore::Open(const std::string& path, Options options) {
  CRED_CHECK_ARG(!path.empty(), "empty database path");
  CRED_CHECK_ARG(options.busy_timeout_ms >= 0, "negative busy_timeout_ms");
  namespace fs = std::filesystem;
  std::error_code error;
  if (fs::is_directory(path, error)) {
    throw StoreError("cannot open session store '" + path + "': it is a directory");
  }
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, error)) {
    throw StoreError("cannot open session store '" + path + "': directory '" + parent.string() +
                     "' does not exist");
  }
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                                 nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close_v2(db);
    throw StoreError("cannot open session store '" + path + "': " + message);
  }
  SessionStore store(path, db);  // closes db if anything below throws
  try {
    sqlite3_busy_timeout(db, options.busy_timeout_ms);
    {
      Statement wal(db, store.path_, "PRAGMA journal_mode=WAL");
      const std::string mode = wal.Step() ? wal.Text(0) : "";
      if (mode != "wal") {
        throw StoreError("session store '" + path + "': cannot use WAL journaling (mode is '" +
                         mode + "'); the store needs a file on a local file system");
      }
    }
    // FULL: the WAL is synced at every commit, so a committed round survives a
    // power cut too; one fsync per round is nothing next to a round's seconds.
    Exec(db, store.path_, "PRAGMA synchronous=FULL");
    MigrateFromVersion1(db, store.path_);
    MigrateFromVersion2(db, store.path_);
    MigrateFromVersion3(db, store.path_);
    Exec(db, store.path_, "PRAGMA foreign_keys=ON");
    Transaction transaction(db, store.path_);
    Exec(db, store.path_, (std::string(kSchemaHead) + kSessionsColumns + kSchemaTail).c_str());
    Statement version(db, store.path_, "SELECT version FROM schema_version");
    if (!version.Step()) {
      Statement insert(db, store.path_, "INSERT INTO schema_version (version) VALUES (?)");
      insert.Bind(1, int64_t{kSchemaVersion}).Step();
    } else if (version.Int(0) != kSchemaVersion) {
      throw StoreError("session store '" + path + "' has schema version " +
                       std::to_string(version.Int(0)) + "; this build reads version " +
                       std::to_string(kSchemaVersion));
    }
    transaction.Commit();
  } catch (const StoreError& e) {
    const std::string what = e.what();
    // Errors from the first statements say only "file is not a database" etc.
    if (what.find(path) == std::string::npos) {
      throw StoreError("cannot open session store '" + path + "': " + what);
    }
    throw;
  }
  return store;
}

namespace {

// The schema version of an open connection, or an error naming what it is.
int64_t ReadSchemaVersion(sqlite3* db, const std::string& path) {
  Statement table(db, path,
                  "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = "
                  "'schema_version'");
  if (!table.Step() || table.Int(0) == 0) {
    throw StoreError("session store '" + path + "' holds no cred session schema");
  }
  Statement version(db, path, "SELECT version FROM schema_version");
  if (!version.Step()) throw StoreError("session store '" + path + "' has no schema version");
  return version.Int(0);
}

}  // namespace

SessionStore SessionStore::OpenReadOnly(const std::string& path) {
  CRED_CHECK_ARG(!path.empty(), "empty database path");
  namespace fs = std::filesystem;
  std::error_code error;
  if (fs::is_directory(path, error)) {
    throw StoreError("cannot open session store '" + path + "': it is a directory");
  }
  if (!fs::exists(path, error)) {
    throw StoreError("cannot open session store '" + path + "': no such file");
  }
  // mode=ro reads a WAL database while a writer has it open; on read-only
  // media, where SQLite cannot create the -shm file, only immutable=1 reads
  // it (safe there: nothing can write it).
  std::string last_error;
  for (const char* query : {"?mode=ro", "?mode=ro&immutable=1"}) {
    std::string uri = "file:";
    for (const char c : fs::absolute(path).string()) {
      if (c == '%' || c == '?' || c == '#') {
        char escaped[4];
        std::snprintf(escaped, sizeof escaped, "%%%02X", static_cast<unsigned char>(c));
        uri += escaped;
      } else {
        uri += c;
      }
    }
    uri += query;
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(uri.c_str(), &db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
    if (rc != SQLITE_OK) {
      last_error = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
      sqlite3_close_v2(db);
      continue;
    }
    SessionStore store(path, db);
    try {
      const int64_t version = ReadSchemaVersion(db, path);
      if (version != kSchemaVersion) {
        throw StoreError("session store '" + path + "' has schema version " +
                         std::to_string(version) + "; this build reads version " +
                         std::to_string(kSchemaVersion) +
                         " (a writable copy is migrated by any cred tool that writes it)");
      }
      Exec(db, path, "PRAGMA foreign_keys=ON");
      return store;
    } catch (const StoreError& e) {
      last_error = e.what();
      // Only a WAL file on read-only media is worth the immutable retry.
      if (last_error.find("unable to open") == std::string::npos &&
          last_error.find("readonly") == std::string::npos &&
          last_error.find("read-only") == std::string::npos) {
        break;
      }
    }
  }
  if (last_error.find(path) != std::string::npos) throw StoreError(last_error);
  throw StoreError("cannot open session store '" + path + "' read-only: " + last_error);
}

void SessionStore::UpsertSession(const SessionRecord& session) {
  ValidateSession(session);
  std::lock_guard<std::mutex> lock(*mutex_);
  Transaction transaction(db_, path_);
  Statement select(db_, path_,
                   (std::string("SELECT ") + kSessionColumns + " FROM sessions WHERE id = ?").c_str());
  select.Bind(1, session.id);
  const std::vector<Value> values = SessionValues(session);
  if (!select.Step()) {
    Statement insert(db_, path_,
                     (std::string("INSERT INTO sessions (") + kSessionColumns +
                      ") VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
                         .c_str());
    insert.BindAll(values).Step();
    transaction.Commit();
    return;
  }
  const SessionRecord stored = SessionFromRow(select);
  if (session.placeholder) return;  // never overwrites what is stored
  if (stored.placeholder) {
    // Rounds recorded before SESSION_START was heard must fit the session.
    Statement rounds(db_, path_,
                     "SELECT round, features_a, theta FROM rounds WHERE session_id = ? LIMIT 1");
    rounds.Bind(1, session.id);
    if (rounds.Step()) {
      const auto features = ParseVector(rounds.Text(1), "stored round features");
      const auto theta = ParseVector(rounds.Text(2), "stored round theta");
      if (features.size() != static_cast<Eigen::Index>(session.feature_names.size()) ||
          theta.size() != session.theta_dim) {
        throw StoreConflict("session " + session.id + ": stored round " +
                            std::to_string(rounds.Int(0)) + " has " +
                            std::to_string(features.size()) + " features and θ of dimension " +
                            std::to_string(theta.size()) + ", the session start says " +
                            std::to_string(session.feature_names.size()) + " and " +
                            std::to_string(session.theta_dim));
      }
    }
    // A placeholder that already heard its SESSION_END keeps its end.
    const bool finished = stored.status != SessionStatus::kRunning;
    Statement update(db_, path_,
                     "UPDATE sessions SET placeholder = 0, domain = ?, method = ?, seed = ?, "
                     "config = ?, feature_names = ?, theta_dim = ?, num_rounds = ?, true_w = ?, "
                     "started_utime = ?, status = ? WHERE id = ?");
    int index = 1;
    for (SessionColumn c : {kDomain, kMethod, kSeed, kConfig, kFeatureNames, kThetaDim,
                            kNumRounds, kTrueW, kStartedUtime}) {
      update.Bind(index++, values[c]);
    }
    update.Bind(index++, finished ? Value(SessionStatusName(stored.status)) : values[kStatus]);
    update.Bind(index, session.id);
    update.Step();
    transaction.Commit();
    return;
  }
  // The identity of a session: everything but its progress.
  const std::vector<Value> stored_values = SessionValues(stored);
  const std::pair<SessionColumn, const char*> identity[] = {
      {kDomain, "domain"},           {kMethod, "method"},       {kSeed, "seed"},
      {kConfig, "config"},           {kFeatureNames, "feature names"},
      {kThetaDim, "theta_dim"},      {kNumRounds, "num_rounds"}, {kTrueW, "true w"}};
  for (const auto& [column, name] : identity) {
    if (!SameValue(values[column], stored_values[column])) {
      throw StoreConflict("session " + session.id + " is stored with a different " + name);
    }
  }
}

SessionStore::CommitSummary SessionStore::CommitRound(const RoundRecord& round,
                                                      const std::vector<RawMessage>& raw) {
  ValidateRound(round);
  for (const RawMessage& m : raw) {
    ValidateMessage(m);
    CRED_CHECK_ARG(m.session_id == round.session_id,
                   "a raw message of session '" << m.session_id << "' committed with round "
                                                << round.round << " of session "
                                                << round.session_id);
  }
  const std::vector<Value> values = RoundValues(round);
  std::lock_guard<std::mutex> lock(*mutex_);
  Transaction transaction(db_, path_);

  Statement session(db_, path_,
                    "SELECT feature_names, theta_dim, placeholder FROM sessions WHERE id = ?");
  session.Bind(1, round.session_id);
  if (!session.Step()) {
    throw StoreError("session store '" + path_ + "': round " + std::to_string(round.round) +
                     " of unknown session " + round.session_id + " (store the session first)");
  }
  const std::string where = "round " + std::to_string(round.round) + " of session " + round.session_id;
  if (session.Int(2) == 0) {
    const auto names = ParseJson(session.Text(0), "feature names").get<std::vector<std::string>>();
    CRED_CHECK_ARG(round.a.features.size() == static_cast<Eigen::Index>(names.size()),
                   where << ": " << round.a.features.size() << " features, the session has "
                         << names.size());
    CRED_CHECK_ARG(round.theta.size() == session.Int(1),
                   where << ": θ of dimension " << round.theta.size() << ", the session's is "
                         << session.Int(1));
  } else {
    Statement other(db_, path_,
                    "SELECT features_a, theta FROM rounds WHERE session_id = ? AND round != ? LIMIT 1");
    other.Bind(1, round.session_id).Bind(2, int64_t{round.round});
    if (other.Step()) {
      const auto features = ParseVector(other.Text(0), "stored round features");
      const auto theta = ParseVector(other.Text(1), "stored round theta");
      CRED_CHECK_ARG(features.size() == round.a.features.size() && theta.size() == round.theta.size(),
                     where << ": " << round.a.features.size() << " features and θ of dimension "
                           << round.theta.size() << ", other rounds of the session have "
                           << features.size() << " and " << theta.size());
    }
  }

  CommitSummary summary;
  Statement existing(db_, path_,
                     (std::string("SELECT ") + kRoundColumns +
                      " FROM rounds WHERE session_id = ? AND round = ?")
                         .c_str());
  existing.Bind(1, round.session_id).Bind(2, int64_t{round.round});
  if (existing.Step()) {
    // utime (when the ROUND was published) is not content: a round
    // re-announced later is the same round. It is the last column.
    // A round stored without its trajectories (the recorder did not hear its
    // QUERY) gains them when delivered again with them; anything else that
    // differs is a conflict.
    constexpr size_t kTrajectoryA = 6, kTrajectoryB = 7;
    std::vector<size_t> filled;
    for (size_t i = 0; i + 1 < values.size(); ++i) {
      if (SameValue(values[i], existing.Column(static_cast<int>(i)))) continue;
      if (i == kTrajectoryA || i == kTrajectoryB) {
        const Trajectory stored = ParseTrajectory("[]", existing.Text(static_cast<int>(i)), where);
        const Trajectory& now = i == kTrajectoryA ? round.a : round.b;
        if (stored.path.empty() && stored.states.empty() && !stored.note.empty() &&
            (!now.path.empty() || !now.states.empty())) {
          filled.push_back(i);
          continue;
        }
      }
      throw StoreConflict(where + " is already stored with a different " + kRoundColumnNames[i]);
    }
    for (const size_t i : filled) {
      Statement update(db_, path_,
                       (std::string("UPDATE rounds SET ") + kRoundColumnNames[i] +
                        " = ? WHERE session_id = ? AND round = ?")
                           .c_str());
      update.Bind(1, values[i]).Bind(2, round.session_id).Bind(3, int64_t{round.round}).Step();
    }
    summary.trajectories_filled = !filled.empty();
  } else {
    Statement insert(db_, path_,
                     (std::string("INSERT INTO rounds (") + kRoundColumns +
                      ") VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
                         .c_str());
    insert.BindAll(values).Step();
    summary.round_inserted = true;
  }
  const CommitSummary messages = InsertMessages(raw);
  summary.messages_inserted = messages.messages_inserted;
  summary.messages_duplicate = messages.messages_duplicate;
  transaction.Commit();
  return summary;
}

SessionStore::CommitSummary SessionStore::AppendMessages(const std::vector<RawMessage>& raw) {
  for (const RawMessage& m : raw) ValidateMessage(m);
  std::lock_guard<std::mutex> lock(*mutex_);
  Transaction transaction(db_, path_);
  const CommitSummary summary = InsertMessages(raw);
  transaction.Commit();
  return summary;
}

SessionStore::CommitSummary SessionStore::InsertMessages(const std::vector<RawMessage>& raw) {
  CommitSummary summary;
  if (raw.empty()) return summary;
  Statement same(db_, path_,
                 "SELECT bytes FROM messages WHERE session_id IS ? AND digest = ? AND channel = ?");
  Statement insert(db_, path_,
                   "INSERT INTO messages (session_id, round, channel, utime, digest, bytes) "
                   "VALUES (?, ?, ?, ?, ?, ?)");
  for (const RawMessage& m : raw) {
    const int64_t digest = Digest(m.bytes);
    same.Reset();
    same.Bind(1, NullableText(m.session_id)).Bind(2, digest).Bind(3, m.channel);
    bool duplicate = false;
    while (!duplicate && same.Step()) duplicate = same.Blob(0) == m.bytes;
    if (duplicate) {
      ++summary.messages_duplicate;
      continue;
    }
    insert.Reset();
    insert.Bind(1, NullableText(m.session_id))
        .Bind(2, m.round ? Value(int64_t{*m.round}) : Value(std::monostate()))
        .Bind(3, m.channel)
        .Bind(4, m.utime)
        .Bind(5, digest)
        .Bind(6, m.bytes)
        .Step();
    ++summary.messages_inserted;
  }
  return summary;
}

void SessionStore::FinishSession(const std::string& session_id, SessionStatus status,
                                 int64_t finished_utime, int rounds_completed,
                                 const std::string& detail) {
  CRED_CHECK_ARG(status != SessionStatus::kRunning,
                 "a session finishes completed, aborted, interrupted or incomplete, not running");
  CRED_CHECK_ARG(rounds_completed >= 0, "negative rounds_completed " << rounds_completed);
  CRED_CHECK_ARG(finished_utime >= 0, "negative finished_utime " << finished_utime);
  std::lock_guard<std::mutex> lock(*mutex_);
  Transaction transaction(db_, path_);
  Statement update(db_, path_,
                   "UPDATE sessions SET status = ?, finished_utime = ?, rounds_completed = ?, "
                   "end_detail = ? WHERE id = ?");
  update.Bind(1, SessionStatusName(status))
      .Bind(2, finished_utime)
      .Bind(3, int64_t{rounds_completed})
      .Bind(4, detail)
      .Bind(5, session_id)
      .Step();
  if (sqlite3_changes(db_) == 0) {
    throw StoreError("session store '" + path_ + "': cannot finish unknown session " + session_id);
  }
  transaction.Commit();
}

int64_t SessionStore::CountRounds(const std::string& session_id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement count(db_, path_, "SELECT count(*) FROM rounds WHERE session_id = ?");
  count.Bind(1, session_id);
  return count.Step() ? count.Int(0) : 0;
}

std::vector<int> SessionStore::RoundNumbers(const std::string& session_id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement select(db_, path_, "SELECT round FROM rounds WHERE session_id = ? ORDER BY round");
  select.Bind(1, session_id);
  std::vector<int> rounds;
  while (select.Step()) rounds.push_back(static_cast<int>(select.Int(0)));
  return rounds;
}

bool SessionStore::ReopenSession(const std::string& session_id) {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement update(db_, path_,
                   "UPDATE sessions SET status = 'running', finished_utime = NULL, "
                   "rounds_completed = NULL, end_detail = '' WHERE id = ? AND status IN "
                   "('interrupted', 'aborted')");
  update.Bind(1, session_id).Step();
  return sqlite3_changes(db_) > 0;
}

std::optional<SessionRecord> SessionStore::LoadSession(const std::string& session_id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement select(db_, path_,
                   (std::string("SELECT ") + kSessionColumns + " FROM sessions WHERE id = ?").c_str());
  select.Bind(1, session_id);
  if (!select.Step()) return std::nullopt;
  return SessionFromRow(select);
}

std::vector<SessionRecord> SessionStore::ListSessions() const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement select(db_, path_,
                   (std::string("SELECT ") + kSessionColumns +
                    " FROM sessions ORDER BY started_utime, id")
                       .c_str());
  std::vector<SessionRecord> sessions;
  while (select.Step()) sessions.push_back(SessionFromRow(select));
  return sessions;
}

std::vector<RoundRecord> SessionStore::LoadRounds(const std::string& session_id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement select(db_, path_,
                   (std::string("SELECT ") + kRoundColumns +
                    " FROM rounds WHERE session_id = ? ORDER BY round")
                       .c_str());
  select.Bind(1, session_id);
  std::vector<RoundRecord> rounds;
  while (select.Step()) rounds.push_back(RoundFromRow(select));
  return rounds;
}

std::optional<RoundRecord> SessionStore::LoadRound(const std::string& session_id, int round) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement select(db_, path_,
                   (std::string("SELECT ") + kRoundColumns +
                    " FROM rounds WHERE session_id = ? AND round = ?")
                       .c_str());
  select.Bind(1, session_id).Bind(2, int64_t{round});
  if (!select.Step()) return std::nullopt;
  return RoundFromRow(select);
}

std::optional<RoundRecord> SessionStore::LastRound(const std::string& session_id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement select(db_, path_,
                   (std::string("SELECT ") + kRoundColumns +
                    " FROM rounds WHERE session_id = ? ORDER BY round DESC LIMIT 1")
                       .c_str());
  select.Bind(1, session_id);
  if (!select.Step()) return std::nullopt;
  return RoundFromRow(select);
}

std::vector<RawMessage> SessionStore::LoadMessages(const std::string& session_id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement select(db_, path_,
                   "SELECT session_id, round, channel, utime, bytes FROM messages "
                   "WHERE session_id IS ? ORDER BY utime, id");
  select.Bind(1, NullableText(session_id));
  std::vector<RawMessage> messages;
  while (select.Step()) {
    RawMessage m;
    m.session_id = select.Text(0);
    if (!select.IsNull(1)) m.round = static_cast<int32_t>(select.Int(1));
    m.channel = select.Text(2);
    m.utime = select.Int(3);
    m.bytes = select.Blob(4);
    messages.push_back(std::move(m));
  }
  return messages;
}

std::string SessionStore::CheckIntegrity() const {
  std::lock_guard<std::mutex> lock(*mutex_);
  Statement check(db_, path_, "PRAGMA integrity_check");
  std::string result;
  while (check.Step()) {
    if (!result.empty()) result += "; ";
    result += check.Text(0);
  }
  return result;
}

}  // namespace cred
