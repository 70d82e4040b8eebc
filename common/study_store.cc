#include "common/study_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <tuple>

#include "common/check.h"
#include "common/sqlite_statement.h"

namespace cred {
namespace {

using sqlite::Exec;
using sqlite::Statement;
using sqlite::Transaction;
using sqlite::Value;

constexpr const char* kStudySchema = R"sql(
CREATE TABLE IF NOT EXISTS studies (
  id TEXT PRIMARY KEY,
  name TEXT NOT NULL,
  plan TEXT NOT NULL,
  created_utime INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS study_participants (
  study_id TEXT NOT NULL REFERENCES studies(id),
  participant INTEGER NOT NULL CHECK (participant >= 0),
  label TEXT NOT NULL,
  simulated INTEGER NOT NULL CHECK (simulated IN (0, 1)),
  beta REAL,
  questionnaire_rule TEXT NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('running', 'completed')),
  started_utime INTEGER NOT NULL,
  finished_utime INTEGER,
  PRIMARY KEY (study_id, participant),
  UNIQUE (study_id, label)
);
CREATE TABLE IF NOT EXISTS study_condition_orders (
  study_id TEXT NOT NULL,
  participant INTEGER NOT NULL,
  task TEXT NOT NULL,
  position INTEGER NOT NULL,
  condition TEXT NOT NULL,
  PRIMARY KEY (study_id, participant, task, position),
  FOREIGN KEY (study_id, participant) REFERENCES study_participants(study_id, participant)
);
CREATE TABLE IF NOT EXISTS study_steps (
  study_id TEXT NOT NULL,
  participant INTEGER NOT NULL,
  step INTEGER NOT NULL CHECK (step >= 0),
  kind TEXT NOT NULL CHECK (kind IN ('consent', 'instructions', 'session', 'questionnaire', 'end')),
  task TEXT NOT NULL,
  condition TEXT NOT NULL,
  session_id TEXT,
  started_utime INTEGER,
  finished_utime INTEGER,
  PRIMARY KEY (study_id, participant, step),
  FOREIGN KEY (study_id, participant) REFERENCES study_participants(study_id, participant)
);
CREATE TABLE IF NOT EXISTS questionnaire_answers (
  study_id TEXT NOT NULL,
  participant INTEGER NOT NULL,
  task TEXT NOT NULL,
  condition TEXT NOT NULL,
  questionnaire TEXT NOT NULL,
  item TEXT NOT NULL,
  value INTEGER NOT NULL,
  utime INTEGER NOT NULL,
  PRIMARY KEY (study_id, participant, task, condition, questionnaire, item),
  FOREIGN KEY (study_id, participant) REFERENCES study_participants(study_id, participant)
);
)sql";

std::string PlanText(const StudyPlan& plan) { return plan.ToJson().dump(); }

bool HasStudyTables(sqlite3* db, const std::string& path) {
  Statement table(db, path,
                  "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'studies'");
  return table.Step() && table.Int(0) > 0;
}

StudyStep StepFromRow(const Statement& row) {
  StudyStep s;
  s.step = static_cast<int>(row.Int(0));
  s.kind = StudyStepKindFromName(row.Text(1));
  s.task = row.Text(2);
  s.condition = row.Text(3);
  s.session_id = row.IsNull(4) ? "" : row.Text(4);
  if (!row.IsNull(5)) s.started_utime = row.Int(5);
  if (!row.IsNull(6)) s.finished_utime = row.Int(6);
  return s;
}

StudyParticipant ParticipantFromRow(const Statement& row) {
  StudyParticipant p;
  p.index = static_cast<int>(row.Int(0));
  p.label = row.Text(1);
  p.simulated = row.Int(2) != 0;
  if (!row.IsNull(3)) p.beta = row.Real(3);
  p.questionnaire_rule = row.Text(4);
  p.completed = row.Text(5) == "completed";
  p.started_utime = row.Int(6);
  if (!row.IsNull(7)) p.finished_utime = row.Int(7);
  return p;
}

constexpr const char* kParticipantColumns =
    "participant, label, simulated, beta, questionnaire_rule, status, started_utime, "
    "finished_utime";
constexpr const char* kStepColumns =
    "step, kind, task, condition, session_id, started_utime, finished_utime";

}  // namespace

std::vector<StudyStep> StudyStepsFor(
    const StudyPlan& plan, int participant,
    const std::function<std::string(const std::string& task, const std::string& condition)>&
        session_id) {
  std::vector<StudyStep> steps;
  for (const StudyStepPlan& s : plan.Steps(participant)) {
    StudyStep step;
    step.step = static_cast<int>(steps.size());
    step.kind = s.kind;
    if (s.task >= 0) step.task = plan.tasks[static_cast<size_t>(s.task)].name;
    if (s.condition >= 0) step.condition = plan.conditions[static_cast<size_t>(s.condition)].name;
    if (s.kind == StudyStepPlan::Kind::kSession) step.session_id = session_id(step.task, step.condition);
    steps.push_back(std::move(step));
  }
  return steps;
}

std::vector<std::vector<std::string>> ConditionOrderNames(const StudyPlan& plan, int participant) {
  std::vector<std::vector<std::string>> orders;
  for (int t = 0; t < static_cast<int>(plan.tasks.size()); ++t) {
    orders.emplace_back();
    for (const int c : plan.ConditionOrder(participant, t)) {
      orders.back().push_back(plan.conditions[static_cast<size_t>(c)].name);
    }
  }
  return orders;
}

StudyStore::StudyStore(SessionStore sessions, bool has_tables)
    : sessions_(std::move(sessions)), has_tables_(has_tables) {}

StudyStore StudyStore::Open(const std::string& path) {
  SessionStore sessions = SessionStore::Open(path);
  {
    std::lock_guard<std::mutex> lock(*sessions.mutex_);
    Transaction transaction(sessions.db_, sessions.path_);
    Exec(sessions.db_, sessions.path_, kStudySchema);
    transaction.Commit();
  }
  return StudyStore(std::move(sessions), true);
}

StudyStore StudyStore::OpenReadOnly(const std::string& path) {
  SessionStore sessions = SessionStore::OpenReadOnly(path);
  const bool has_tables = HasStudyTables(sessions.db_, sessions.path_);
  return StudyStore(std::move(sessions), has_tables);
}

void StudyStore::UpsertStudy(const std::string& study_id, const StudyPlan& plan, int64_t utime) {
  CRED_CHECK_ARG(!study_id.empty(), "empty study id");
  CRED_CHECK_ARG(has_tables_, path() << " has no study tables");
  sqlite3* db = sessions_.db_;
  const std::string& path = sessions_.path_;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Transaction transaction(db, path);
  Statement select(db, path, "SELECT plan FROM studies WHERE id = ?");
  select.Bind(1, study_id);
  const std::string text = PlanText(plan);
  if (select.Step()) {
    if (select.Text(0) != text) {
      throw StoreConflict("study '" + study_id + "' in " + path +
                          " was started with a different plan; give another --study-id, or "
                          "the plan it was started with");
    }
    return;
  }
  Statement insert(db, path, "INSERT INTO studies (id, name, plan, created_utime) VALUES (?, ?, ?, ?)");
  insert.BindAll({study_id, plan.name, text, utime}).Step();
  transaction.Commit();
}

std::optional<StudyPlan> StudyStore::LoadStudy(const std::string& study_id) const {
  if (!has_tables_) return std::nullopt;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Statement select(sessions_.db_, sessions_.path_, "SELECT plan FROM studies WHERE id = ?");
  select.Bind(1, study_id);
  if (!select.Step()) return std::nullopt;
  return StudyPlan::FromJson(nlohmann::json::parse(select.Text(0)));
}

std::vector<std::string> StudyStore::ListStudies() const {
  std::vector<std::string> ids;
  if (!has_tables_) return ids;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Statement select(sessions_.db_, sessions_.path_, "SELECT id FROM studies ORDER BY created_utime, id");
  while (select.Step()) ids.push_back(select.Text(0));
  return ids;
}

void StudyStore::EnrollParticipant(const std::string& study_id, const StudyParticipant& participant,
                                   const std::vector<std::vector<std::string>>& condition_orders,
                                   const std::vector<StudyStep>& steps) {
  CRED_CHECK_ARG(has_tables_, path() << " has no study tables");
  CRED_CHECK_ARG(participant.index >= 0, "participant index " << participant.index << " < 0");
  CRED_CHECK_ARG(!participant.label.empty(), "participant " << participant.index << " has no label");
  sqlite3* db = sessions_.db_;
  const std::string& path = sessions_.path_;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Transaction transaction(db, path);
  Statement study(db, path, "SELECT plan FROM studies WHERE id = ?");
  study.Bind(1, study_id);
  if (!study.Step()) throw StoreError("study '" + study_id + "' is not stored in " + path);
  const StudyPlan plan = StudyPlan::FromJson(nlohmann::json::parse(study.Text(0)));
  CRED_CHECK_ARG(condition_orders.size() == plan.tasks.size(),
                 "participant " << participant.label << ": " << condition_orders.size()
                                << " condition orders for " << plan.tasks.size() << " tasks");
  const std::string who = "participant " + std::to_string(participant.index) + " ('" +
                          participant.label + "') of study '" + study_id + "'";
  Statement select(db, path,
                   (std::string("SELECT ") + kParticipantColumns +
                    " FROM study_participants WHERE study_id = ? AND (participant = ? OR label = ?)")
                       .c_str());
  select.BindAll({study_id, int64_t{participant.index}, participant.label});
  if (select.Step()) {
    const StudyParticipant stored = ParticipantFromRow(select);
    if (stored.index != participant.index || stored.label != participant.label ||
        stored.simulated != participant.simulated || stored.beta != participant.beta ||
        stored.questionnaire_rule != participant.questionnaire_rule) {
      throw StoreConflict(who + " conflicts with stored participant " +
                          std::to_string(stored.index) + " ('" + stored.label + "')");
    }
    return;  // enrolled before: its orders and steps are stored with it
  }
  Statement insert(db, path,
                   (std::string("INSERT INTO study_participants (study_id, ") + kParticipantColumns +
                    ") VALUES (?, ?, ?, ?, ?, ?, 'running', ?, NULL)")
                       .c_str());
  insert
      .BindAll({study_id, int64_t{participant.index}, participant.label,
                int64_t{participant.simulated ? 1 : 0},
                participant.beta ? Value(*participant.beta) : Value(std::monostate()),
                participant.questionnaire_rule, participant.started_utime})
      .Step();
  Statement order(db, path,
                  "INSERT INTO study_condition_orders (study_id, participant, task, position, "
                  "condition) VALUES (?, ?, ?, ?, ?)");
  for (size_t t = 0; t < condition_orders.size(); ++t) {
    for (size_t i = 0; i < condition_orders[t].size(); ++i) {
      order.Reset();
      order.BindAll({study_id, int64_t{participant.index}, plan.tasks[t].name,
                     static_cast<int64_t>(i), condition_orders[t][i]})
          .Step();
    }
  }
  Statement step(db, path,
                 "INSERT INTO study_steps (study_id, participant, step, kind, task, condition, "
                 "session_id) VALUES (?, ?, ?, ?, ?, ?, ?)");
  for (size_t i = 0; i < steps.size(); ++i) {
    const StudyStep& s = steps[i];
    CRED_CHECK_ARG(s.step == static_cast<int>(i), who << ": step " << i << " is numbered " << s.step);
    CRED_CHECK_ARG((s.kind == StudyStepPlan::Kind::kSession) == !s.session_id.empty(),
                   who << ": step " << i << " (" << StudyStepKindName(s.kind)
                       << ") must have a session id exactly when it is a session");
    step.Reset();
    step.BindAll({study_id, int64_t{participant.index}, int64_t{s.step}, StudyStepKindName(s.kind),
                  s.task, s.condition,
                  s.session_id.empty() ? Value(std::monostate()) : Value(s.session_id)})
        .Step();
  }
  transaction.Commit();
}

std::vector<StudyParticipant> StudyStore::ListParticipants(const std::string& study_id) const {
  std::vector<StudyParticipant> out;
  if (!has_tables_) return out;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Statement select(sessions_.db_, sessions_.path_,
                   (std::string("SELECT ") + kParticipantColumns +
                    " FROM study_participants WHERE study_id = ? ORDER BY participant")
                       .c_str());
  select.Bind(1, study_id);
  while (select.Step()) out.push_back(ParticipantFromRow(select));
  return out;
}

std::optional<StudyParticipant> StudyStore::FindParticipant(const std::string& study_id,
                                                            const std::string& label) const {
  if (!has_tables_) return std::nullopt;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Statement select(sessions_.db_, sessions_.path_,
                   (std::string("SELECT ") + kParticipantColumns +
                    " FROM study_participants WHERE study_id = ? AND label = ?")
                       .c_str());
  select.BindAll({study_id, label});
  if (!select.Step()) return std::nullopt;
  return ParticipantFromRow(select);
}

std::vector<std::vector<std::string>> StudyStore::ConditionOrders(const std::string& study_id,
                                                                  int participant) const {
  const std::optional<StudyPlan> plan = LoadStudy(study_id);
  std::vector<std::vector<std::string>> orders;
  if (!plan) return orders;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Statement select(sessions_.db_, sessions_.path_,
                   "SELECT condition FROM study_condition_orders WHERE study_id = ? AND "
                   "participant = ? AND task = ? ORDER BY position");
  for (const StudyTask& task : plan->tasks) {
    select.Reset();
    select.BindAll({study_id, int64_t{participant}, task.name});
    orders.emplace_back();
    while (select.Step()) orders.back().push_back(select.Text(0));
  }
  return orders;
}

std::vector<StudyStep> StudyStore::LoadSteps(const std::string& study_id, int participant) const {
  std::vector<StudyStep> out;
  if (!has_tables_) return out;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Statement select(sessions_.db_, sessions_.path_,
                   (std::string("SELECT ") + kStepColumns +
                    " FROM study_steps WHERE study_id = ? AND participant = ? ORDER BY step")
                       .c_str());
  select.BindAll({study_id, int64_t{participant}});
  while (select.Step()) out.push_back(StepFromRow(select));
  return out;
}

void StudyStore::StartStep(const std::string& study_id, int participant, int step, int64_t utime) {
  CRED_CHECK_ARG(has_tables_, path() << " has no study tables");
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Transaction transaction(sessions_.db_, sessions_.path_);
  Statement update(sessions_.db_, sessions_.path_,
                   "UPDATE study_steps SET started_utime = ? WHERE study_id = ? AND participant = ? "
                   "AND step = ? AND started_utime IS NULL");
  update.BindAll({utime, study_id, int64_t{participant}, int64_t{step}}).Step();
  transaction.Commit();
}

void StudyStore::FinishStep(const std::string& study_id, int participant, int step, int64_t utime,
                            const std::vector<QuestionnaireAnswer>& answers) {
  CRED_CHECK_ARG(has_tables_, path() << " has no study tables");
  sqlite3* db = sessions_.db_;
  const std::string& path = sessions_.path_;
  const std::string where = "step " + std::to_string(step) + " of participant " +
                            std::to_string(participant) + " of study '" + study_id + "'";
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Transaction transaction(db, path);
  Statement select(db, path,
                   (std::string("SELECT ") + kStepColumns +
                    " FROM study_steps WHERE study_id = ? AND participant = ? AND step = ?")
                       .c_str());
  select.BindAll({study_id, int64_t{participant}, int64_t{step}});
  if (!select.Step()) throw StoreError(where + " is not stored in " + path);
  const StudyStep stored = StepFromRow(select);
  CRED_CHECK_ARG(answers.empty() || stored.kind == StudyStepPlan::Kind::kQuestionnaire,
                 where << " is a " << StudyStepKindName(stored.kind)
                       << " step and takes no questionnaire answers");
  for (const QuestionnaireAnswer& a : answers) {
    CRED_CHECK_ARG(a.task == stored.task && a.condition == stored.condition,
                   where << ": an answer for task '" << a.task << "', condition '" << a.condition
                         << "' (the step is task '" << stored.task << "', condition '"
                         << stored.condition << "')");
    CRED_CHECK_ARG(!a.questionnaire.empty() && !a.item.empty(),
                   where << ": an answer without questionnaire or item");
  }
  Statement existing(db, path,
                     "SELECT questionnaire, item, value FROM questionnaire_answers WHERE study_id = ? "
                     "AND participant = ? AND task = ? AND condition = ? ORDER BY questionnaire, item");
  existing.BindAll({study_id, int64_t{participant}, stored.task, stored.condition});
  std::vector<std::tuple<std::string, std::string, int64_t>> have, want;
  while (existing.Step()) have.emplace_back(existing.Text(0), existing.Text(1), existing.Int(2));
  for (const QuestionnaireAnswer& a : answers) want.emplace_back(a.questionnaire, a.item, a.value);
  std::sort(want.begin(), want.end());
  if (stored.done()) {
    if (have != want) throw StoreConflict(where + " is done with other questionnaire answers");
    return;
  }
  if (!have.empty()) throw StoreError(where + ": answers stored for a step not done");
  Statement insert(db, path,
                   "INSERT INTO questionnaire_answers (study_id, participant, task, condition, "
                   "questionnaire, item, value, utime) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  for (const QuestionnaireAnswer& a : answers) {
    insert.Reset();
    insert
        .BindAll({study_id, int64_t{participant}, a.task, a.condition, a.questionnaire, a.item,
                  int64_t{a.value}, a.utime})
        .Step();
  }
  Statement update(db, path,
                   "UPDATE study_steps SET finished_utime = ?, started_utime = coalesce("
                   "started_utime, ?) WHERE study_id = ? AND participant = ? AND step = ?");
  update.BindAll({utime, utime, study_id, int64_t{participant}, int64_t{step}}).Step();
  transaction.Commit();
}

void StudyStore::FinishParticipant(const std::string& study_id, int participant, int64_t utime) {
  CRED_CHECK_ARG(has_tables_, path() << " has no study tables");
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Transaction transaction(sessions_.db_, sessions_.path_);
  Statement pending(sessions_.db_, sessions_.path_,
                    "SELECT count(*) FROM study_steps WHERE study_id = ? AND participant = ? AND "
                    "finished_utime IS NULL");
  pending.BindAll({study_id, int64_t{participant}});
  pending.Step();
  if (pending.Int(0) > 0) {
    throw StoreError("participant " + std::to_string(participant) + " of study '" + study_id +
                     "' has " + std::to_string(pending.Int(0)) + " steps not done");
  }
  Statement update(sessions_.db_, sessions_.path_,
                   "UPDATE study_participants SET status = 'completed', finished_utime = ? WHERE "
                   "study_id = ? AND participant = ? AND status = 'running'");
  update.BindAll({utime, study_id, int64_t{participant}}).Step();
  transaction.Commit();
}

std::vector<QuestionnaireAnswer> StudyStore::LoadAnswers(const std::string& study_id,
                                                         int participant) const {
  std::vector<QuestionnaireAnswer> out;
  if (!has_tables_) return out;
  std::lock_guard<std::mutex> lock(*sessions_.mutex_);
  Statement select(sessions_.db_, sessions_.path_,
                   "SELECT task, condition, questionnaire, item, value, utime FROM "
                   "questionnaire_answers WHERE study_id = ? AND participant = ? ORDER BY utime, "
                   "task, condition, questionnaire, item");
  select.BindAll({study_id, int64_t{participant}});
  while (select.Step()) {
    out.push_back({select.Text(0), select.Text(1), select.Text(2), select.Text(3),
                   static_cast<int>(select.Int(4)), select.Int(5)});
  }
  return out;
}

}  // namespace cred
