#pragma once
// The study store: a user study's plan, its participants, their condition
// orders, the steps each has done and their questionnaire answers, in the
// session database beside the sessions (docs/study.md). Each condition's
// session is an ordinary session of the session store, linked from its step.
//
// Durability and idempotency as in the session store: WAL, synchronous=FULL,
// every write one transaction. Enrolling a participant again with the same
// content, or finishing a finished step again with the same answers, is a
// no-op; different content is a StoreConflict and changes nothing. So a
// study process killed at any point leaves every participant's steps either
// done with all their data or not done, and a restarted one resumes at the
// first step not done.
//
// Tables (created by Open when absent; the sessions' schema version is
// unchanged, a file without them simply holds no study):
//   studies(id PK, name, plan JSON, created_utime)
//   study_participants(study_id, participant, label, simulated, beta|NULL,
//                      questionnaire_rule, status, started_utime,
//                      finished_utime|NULL, PK(study_id, participant),
//                      UNIQUE(study_id, label))
//   study_condition_orders(study_id, participant, task, position, condition,
//                          PK(study_id, participant, task, position))
//   study_steps(study_id, participant, step, kind, task, condition,
//               session_id|NULL, started_utime|NULL, finished_utime|NULL,
//               PK(study_id, participant, step))
//   questionnaire_answers(study_id, participant, task, condition,
//                         questionnaire, item, value, utime,
//                         PK(study_id, participant, task, condition,
//                            questionnaire, item))

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/session_store.h"
#include "common/study_plan.h"

namespace cred {

struct StudyParticipant {
  int index = 0;      // 0-based; picks the condition order (StudyPlan::ConditionOrder)
  std::string label;  // the id the participant gave, or the one assigned ("P01")
  bool simulated = false;
  std::optional<double> beta;      // a simulated participant's Boltzmann β
  std::string questionnaire_rule;  // a simulated participant's: "rule" or "empty"; "" for people
  bool completed = false;
  int64_t started_utime = 0;
  std::optional<int64_t> finished_utime;
};

struct StudyStep {
  int step = 0;  // 0-based position in StudyPlan::Steps
  StudyStepPlan::Kind kind = StudyStepPlan::Kind::kConsent;
  std::string task;       // "" for consent and end
  std::string condition;  // session and questionnaire steps only
  std::string session_id;  // session steps: the condition's session
  std::optional<int64_t> started_utime;
  std::optional<int64_t> finished_utime;
  bool done() const { return finished_utime.has_value(); }
};

struct QuestionnaireAnswer {
  std::string task, condition;
  std::string questionnaire;  // the plan's questionnaire id, e.g. "tlx"
  std::string item;           // a NASA-TLX scale's name, or "rating" for a Likert item
  int value = 0;              // 1..points
  int64_t utime = 0;
};

// Participant p's steps as EnrollParticipant takes them: StudyPlan::Steps
// with the task and condition names, each session step's id made by
// session_id(task, condition).
std::vector<StudyStep> StudyStepsFor(
    const StudyPlan& plan, int participant,
    const std::function<std::string(const std::string& task, const std::string& condition)>&
        session_id);
// Participant p's condition names per task, in StudyPlan::ConditionOrder.
std::vector<std::vector<std::string>> ConditionOrderNames(const StudyPlan& plan, int participant);

class StudyStore {
 public:
  // Opens (creating if absent) the session database at path with
  // SessionStore::Open, then creates the study tables if absent. Throws
  // StoreError as SessionStore::Open does.
  static StudyStore Open(const std::string& path);
  // Reads only (SessionStore::OpenReadOnly); a file without study tables
  // reads as holding no study. Writes throw StoreError.
  static StudyStore OpenReadOnly(const std::string& path);

  const std::string& path() const { return sessions_.path(); }
  // The sessions of the same file.
  SessionStore& sessions() { return sessions_; }
  const SessionStore& sessions() const { return sessions_; }

  // Stores the study with its plan; for a stored study the plan must be the
  // same (StoreConflict naming the study otherwise: a changed plan would
  // mix two designs in one analysis).
  void UpsertStudy(const std::string& study_id, const StudyPlan& plan, int64_t utime);
  std::optional<StudyPlan> LoadStudy(const std::string& study_id) const;
  std::vector<std::string> ListStudies() const;

  // Stores the participant, their condition order per task and their steps
  // (all not done) in one transaction. The same content again is a no-op.
  void EnrollParticipant(const std::string& study_id, const StudyParticipant& participant,
                         const std::vector<std::vector<std::string>>& condition_orders,
                         const std::vector<StudyStep>& steps);
  std::vector<StudyParticipant> ListParticipants(const std::string& study_id) const;
  std::optional<StudyParticipant> FindParticipant(const std::string& study_id,
                                                  const std::string& label) const;
  // The participant's condition names per task (the plan's task order).
  std::vector<std::vector<std::string>> ConditionOrders(const std::string& study_id,
                                                        int participant) const;
  std::vector<StudyStep> LoadSteps(const std::string& study_id, int participant) const;

  // Sets the step's start time unless it has one.
  void StartStep(const std::string& study_id, int participant, int step, int64_t utime);
  // Marks the step done, storing its questionnaire answers, in one
  // transaction. A done step again with the same answers is a no-op (its
  // finish time is kept); other answers are a StoreConflict.
  void FinishStep(const std::string& study_id, int participant, int step, int64_t utime,
                  const std::vector<QuestionnaireAnswer>& answers = {});
  // Marks the participant completed (every step done).
  void FinishParticipant(const std::string& study_id, int participant, int64_t utime);
  std::vector<QuestionnaireAnswer> LoadAnswers(const std::string& study_id, int participant) const;

 private:
  StudyStore(SessionStore sessions, bool has_tables);

  SessionStore sessions_;  // its connection and lock serve the study tables too
  bool has_tables_ = true;
};

}  // namespace cred
