#include "common/study_store.h"

#include <gtest/gtest.h>

#include "common/check.h"
#include "common/testing/temp_dir.h"

namespace cred {
namespace {

const std::string kPaperPlan = std::string(CRED_SOURCE_DIR) + "/deploy/studies/cred-paper.json";

// Participant p of the plan with the runner's steps (session ids filled in).
void Enroll(StudyStore& store, const StudyPlan& plan, int p, const std::string& label) {
  StudyParticipant participant;
  participant.index = p;
  participant.label = label;
  participant.simulated = true;
  participant.beta = 2.5;
  participant.questionnaire_rule = "rule";
  participant.started_utime = 1000;
  const std::vector<StudyStep> steps =
      StudyStepsFor(plan, p, [&](const std::string& task, const std::string& condition) {
        return label + "-" + task + "-" + condition;
      });
  store.EnrollParticipant("paper", participant, ConditionOrderNames(plan, p), steps);
}

TEST(StudyStoreTest, StoresAParticipantsWayAndResumesWhereItStopped) {
  testing::TempDir dir;
  const StudyPlan plan = StudyPlan::Load(kPaperPlan);
  {
    StudyStore store = StudyStore::Open(dir.File("study.db"));
    store.UpsertStudy("paper", plan, 1);
    store.UpsertStudy("paper", plan, 2);  // again: no-op
    Enroll(store, plan, 0, "P01");
    Enroll(store, plan, 0, "P01");  // again: no-op
    Enroll(store, plan, 1, "P02");
    store.StartStep("paper", 0, 0, 10);
    store.FinishStep("paper", 0, 0, 11);
    store.FinishStep("paper", 0, 1, 12);
    // Step 3 is the first task's first questionnaire.
    const std::vector<StudyStep> steps = store.LoadSteps("paper", 0);
    ASSERT_EQ(steps[3].kind, StudyStepPlan::Kind::kQuestionnaire);
    const std::vector<QuestionnaireAnswer> answers = {
        {steps[3].task, steps[3].condition, "ease", "rating", 6, 20},
        {steps[3].task, steps[3].condition, "tlx", "effort", 2, 20}};
    store.FinishStep("paper", 0, 3, 20, answers);
    store.FinishStep("paper", 0, 3, 25, answers);  // again: no-op
    std::vector<QuestionnaireAnswer> other = answers;
    other[0].value = 5;
    EXPECT_THROW(store.FinishStep("paper", 0, 3, 26, other), StoreConflict);
    EXPECT_THROW(store.FinishParticipant("paper", 0, 30), StoreError);  // steps not done
  }
  // Reopened read-only: everything as written, and nothing else.
  const StudyStore store = StudyStore::OpenReadOnly(dir.File("study.db"));
  EXPECT_EQ(store.ListStudies(), std::vector<std::string>{"paper"});
  ASSERT_TRUE(store.LoadStudy("paper").has_value());
  EXPECT_EQ(store.LoadStudy("paper")->ToJson(), plan.ToJson());
  const auto participants = store.ListParticipants("paper");
  ASSERT_EQ(participants.size(), 2u);
  EXPECT_EQ(participants[1].label, "P02");
  EXPECT_EQ(participants[0].beta, 2.5);
  EXPECT_FALSE(participants[0].completed);
  const auto steps = store.LoadSteps("paper", 0);
  ASSERT_EQ(steps.size(), plan.Steps(0).size());
  EXPECT_EQ(steps[0].started_utime, 10);
  EXPECT_EQ(steps[0].finished_utime, 11);
  EXPECT_EQ(steps[1].started_utime, 12);  // finishing sets a missing start
  EXPECT_FALSE(steps[2].done());
  EXPECT_EQ(steps[2].session_id, "P01-" + steps[2].task + "-" + steps[2].condition);
  EXPECT_EQ(steps[3].finished_utime, 20);
  const auto stored = store.LoadAnswers("paper", 0);
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[0].value + stored[1].value, 8);
  const auto orders = store.ConditionOrders("paper", 1);
  ASSERT_EQ(orders.size(), 2u);
  EXPECT_EQ(orders[0][0], plan.conditions[plan.ConditionOrder(1, 0)[0]].name);
  EXPECT_THROW(const_cast<StudyStore&>(store).FinishStep("paper", 0, 2, 40), StoreError);
}

TEST(StudyStoreTest, RefusesAChangedPlanAndAClashingParticipant) {
  testing::TempDir dir;
  StudyStore store = StudyStore::Open(dir.File("study.db"));
  StudyPlan plan = StudyPlan::Load(kPaperPlan);
  store.UpsertStudy("paper", plan, 1);
  StudyPlan changed = plan;
  changed.queries_per_condition = 8;
  EXPECT_THROW(store.UpsertStudy("paper", changed, 2), StoreConflict);
  Enroll(store, plan, 0, "P01");
  EXPECT_THROW(Enroll(store, plan, 1, "P01"), StoreConflict);  // a label taken by another index
  EXPECT_EQ(store.ListParticipants("paper").size(), 1u);
}

TEST(StudyStoreTest, AFileWithoutStudiesReadsAsHoldingNone) {
  testing::TempDir dir;
  SessionStore::Open(dir.File("sessions.db"));
  const StudyStore store = StudyStore::OpenReadOnly(dir.File("sessions.db"));
  EXPECT_TRUE(store.ListStudies().empty());
  EXPECT_FALSE(store.LoadStudy("any").has_value());
  EXPECT_THROW(StudyStore::OpenReadOnly(dir.File("missing.db")), StoreError);
}

}  // namespace
}  // namespace cred
