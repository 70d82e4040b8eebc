#pragma once
// The session store: sessions, their completed rounds and every raw message
// of the pipeline in one SQLite database (DESIGN.md section 7). Plain structs
// in, SQLite out; no LCM here.
//
// Durability: WAL journal with synchronous=FULL. Each CommitRound is one
// transaction (the round row plus its raw messages), so a crash at any point
// leaves every round either complete with its messages or absent, and no
// committed round is lost even to a power cut. Several processes may read
// while one writes (WAL); writers wait up to busy_timeout_ms for each other.
//
// Idempotency: storing a round again with identical content (every field but
// its utime) is a no-op (a re-delivered or re-announced ROUND, a replayed
// session); different content for a stored (session, round) is a
// StoreConflict and changes nothing. A raw message is
// stored once: a byte-identical message on the same channel of the same
// session is a duplicate (the header's seq and utime make distinct messages
// distinct).
//
// All methods are thread-safe (one connection, serialised by a mutex).
//
// Layout (schema version kSchemaVersion):
//   sessions(id PK, placeholder, domain, method, seed, config JSON, feature_names JSON,
//            theta_dim, num_rounds, true_w JSON|NULL, started_utime,
//            finished_utime|NULL, status, rounds_completed|NULL, end_detail)
//   rounds(session_id, round, method, theta JSON, features_a JSON,
//          features_b JSON, trajectory_a JSON, trajectory_b JSON, info_gain,
//          answer, belief_mean JSON, accuracy|NULL, wall_ms, generation_ms,
//          environments_evaluated, utime, response_ms|NULL, answer_source|NULL,
//          trajectory_accuracy|NULL, distinct_candidates|NULL, PK(session_id, round))
//          trajectory_* = {"path": [[x, y], ...], "states": [...],
//                          "reached_goal": bool, "note": "..."}
//   messages(id PK, session_id|NULL, round|NULL, channel, utime, digest, bytes)

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/domain.h"

struct sqlite3;

namespace cred {

// The database could not be opened, read or written.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A write contradicts what is stored (same round, different content).
class StoreConflict : public StoreError {
 public:
  using StoreError::StoreError;
};

// completed: every round 1..num_rounds is stored; incomplete: the designer
// finished but rounds are missing (end_detail lists them); aborted: a service
// failed or fell silent past the deadline; interrupted: stopped by a signal.
// Interrupted and aborted sessions can be resumed (cred run --resume).
enum class SessionStatus { kRunning, kCompleted, kAborted, kInterrupted, kIncomplete };
// "running", "completed", "aborted", "interrupted", "incomplete".
std::string SessionStatusName(SessionStatus status);

struct SessionRecord {
  std::string id;
  // True when the session is known only from its messages' headers (its
  // SESSION_START was not heard); then domain, method, config and features
  // are unknown and a later non-placeholder upsert fills them in.
  bool placeholder = false;
  std::string domain;                      // may be empty only for placeholders
  std::string method;                      // may be empty only for placeholders
  uint64_t seed = 0;
  std::string config_json = "{}";          // the full configuration, JSON text
  std::vector<std::string> feature_names;  // may be empty only for placeholders
  int theta_dim = 0;
  int num_rounds = 0;
  std::optional<Eigen::VectorXd> true_w;   // simulated users only
  int64_t started_utime = 0;
  SessionStatus status = SessionStatus::kRunning;
  // Set by FinishSession.
  std::optional<int64_t> finished_utime;
  std::optional<int> rounds_completed;
  std::string end_detail;
};

struct RoundRecord {
  std::string session_id;
  int round = 0;
  std::string method;
  Eigen::VectorXd theta;  // the round's environment
  Trajectory a;           // shown as A; a.features is Φ(ξ_A)
  Trajectory b;
  double info_gain = 0;   // bits
  int answer = 1;         // +1: A preferred, -1: B preferred
  Eigen::VectorXd belief_mean;     // after the answer
  std::optional<double> accuracy;  // Pearson r, when the ground truth is known
  // Pearson r of the true and estimated rewards over real trajectories of the
  // domain (common/accuracy.h TrajectoryAccuracy); unknown where accuracy is,
  // and in rounds stored by schema version 3 or earlier.
  std::optional<double> trajectory_accuracy;
  // Candidates with distinct features in the query's environment (Query::
  // distinct_candidates); unknown in rounds stored by version 3 or earlier.
  std::optional<int> distinct_candidates;
  double wall_ms = 0;
  double generation_ms = 0;
  int environments_evaluated = 0;
  // The answerer's response time (a web page measures it in the browser) and
  // who answered ("simulated", "terminal", "web"); unknown in rounds stored
  // by schema version 2.
  std::optional<double> response_ms;
  std::string answer_source;
  int64_t utime = 0;      // when the round was completed (its ROUND header)
};

struct RawMessage {
  std::string session_id;        // "" when the message belongs to no session
  std::optional<int32_t> round;  // the header's round, when it has one
  std::string channel;
  int64_t utime = 0;             // receive time, microseconds since the epoch
  std::vector<uint8_t> bytes;
};

class SessionStore {
 public:
  // Version 1 files are migrated on open.
  static constexpr int kSchemaVersion = 4;

  struct Options {
    // How long a write waits for another connection's transaction.
    int busy_timeout_ms = 5000;
  };

  struct CommitSummary {
    bool round_inserted = false;  // false: an identical round was already stored
    // The round was stored without trajectories (noted, no path or states)
    // and this commit filled them in.
    bool trajectories_filled = false;
    int messages_inserted = 0;
    int messages_duplicate = 0;   // already stored byte-for-byte
  };

  // Opens (creating if absent) the database at path, in WAL mode, creating
  // the schema if absent. Throws StoreError naming the path when it cannot be
  // opened or written (a directory, a missing parent directory, a file that
  // is not a SQLite database, another schema version).
  static SessionStore Open(const std::string& path, Options options);
  static SessionStore Open(const std::string& path) { return Open(path, Options()); }

  // Opens an existing database for reading only: never creates, migrates or
  // writes a file, and works on read-only media (a WAL file whose -shm cannot
  // be made there is read as immutable). Throws StoreError naming the path
  // for a missing file, one that is not a session store, or another schema
  // version (an older file is migrated by opening it once with Open). Every
  // write method of the returned store throws StoreError.
  static SessionStore OpenReadOnly(const std::string& path);

  SessionStore(SessionStore&& other) noexcept;
  SessionStore& operator=(SessionStore&& other) noexcept;
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;
  ~SessionStore();

  const std::string& path() const { return path_; }

  // Inserts the session, or fills in a placeholder. For a stored session with
  // the same domain, method, seed, config, features, θ dimension, rounds and
  // true w it is a no-op (status and end are kept); different content is a
  // StoreConflict. A placeholder record never overwrites a stored session;
  // filling in a placeholder keeps its status when it already finished.
  void UpsertSession(const SessionRecord& session);

  // Stores a completed round and its raw messages in one transaction. The
  // session must be stored (a placeholder will do). A stored round whose
  // trajectories were not recorded (a note, no path, no states) takes them
  // from an otherwise identical round. Throws InvalidArgument for
  // an invalid record (non-finite values, dimensions that disagree with each
  // other or with the session, answer not ±1, messages of another session),
  // StoreConflict for a stored round with different content; in both cases
  // nothing is written.
  CommitSummary CommitRound(const RoundRecord& round, const std::vector<RawMessage>& raw);

  // Stores messages outside a round (heartbeats, messages after a round's
  // commit, rounds that never completed) in one transaction.
  CommitSummary AppendMessages(const std::vector<RawMessage>& raw);

  // Marks a stored session finished with `status` (not kRunning).
  void FinishSession(const std::string& session_id, SessionStatus status, int64_t finished_utime,
                     int rounds_completed, const std::string& detail);

  // Marks an interrupted or aborted session running again (a resumed
  // session); returns false, changing nothing, for any other status.
  bool ReopenSession(const std::string& session_id);

  std::optional<SessionRecord> LoadSession(const std::string& session_id) const;
  // Every session, oldest first.
  std::vector<SessionRecord> ListSessions() const;
  // The session's rounds in round order.
  std::vector<RoundRecord> LoadRounds(const std::string& session_id) const;
  std::optional<RoundRecord> LoadRound(const std::string& session_id, int round) const;
  // How many rounds of the session are stored, and which (ascending).
  int64_t CountRounds(const std::string& session_id) const;
  std::vector<int> RoundNumbers(const std::string& session_id) const;
  // The highest-numbered stored round: where a restarted service resumes.
  std::optional<RoundRecord> LastRound(const std::string& session_id) const;
  // The session's raw messages in the order they were received (utime; ties
  // in the order stored). "" loads the messages that belong to no session.
  std::vector<RawMessage> LoadMessages(const std::string& session_id) const;

  // SQLite's integrity check: "ok", or the problems it found.
  std::string CheckIntegrity() const;

 private:
  friend class StudyStore;  // its tables share this file, connection and lock
  SessionStore(std::string path, sqlite3* db);
  CommitSummary InsertMessages(const std::vector<RawMessage>& raw);

  std::string path_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<std::mutex> mutex_;  // movable store
};

}  // namespace cred
