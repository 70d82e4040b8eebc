#include "common/study_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include "common/check.h"
#include "common/testing/temp_dir.h"

namespace cred {
namespace {

const std::string kPaperPlan = std::string(CRED_SOURCE_DIR) + "/deploy/studies/cred-paper.json";

bool IsPermutation(std::vector<int> order, int k) {
  std::sort(order.begin(), order.end());
  for (int i = 0; i < k; ++i) {
    if (static_cast<int>(order.size()) != k || order[i] != i) return false;
  }
  return true;
}

// Williams' design: every row a permutation, and every ordered pair of
// distinct conditions adjacent equally often (carry-over balance).
TEST(BalancedLatinSquareTest, RowsArePermutationsWithBalancedCarryOver) {
  for (int k = 1; k <= 7; ++k) {
    SCOPED_TRACE(k);
    const auto rows = BalancedLatinSquare(k);
    ASSERT_EQ(static_cast<int>(rows.size()), k % 2 == 0 ? k : 2 * k);
    std::map<std::pair<int, int>, int> follows;
    std::vector<std::map<int, int>> at_position(static_cast<size_t>(k));
    for (const auto& row : rows) {
      ASSERT_TRUE(IsPermutation(row, k));
      for (int j = 0; j + 1 < k; ++j) ++follows[{row[j], row[j + 1]}];
      for (int j = 0; j < k; ++j) ++at_position[static_cast<size_t>(j)][row[j]];
    }
    const int expected = k % 2 == 0 ? 1 : 2;
    EXPECT_EQ(static_cast<int>(follows.size()), k * (k - 1));
    for (const auto& [pair, count] : follows) EXPECT_EQ(count, expected);
    // And every condition at every position equally often.
    for (const auto& position : at_position) {
      for (const auto& [condition, count] : position) EXPECT_EQ(count, expected);
    }
  }
  EXPECT_EQ(BalancedLatinSquare(4)[0], (std::vector<int>{0, 1, 3, 2}));
  EXPECT_THROW(BalancedLatinSquare(0), InvalidArgument);
}

TEST(StudyPlanTest, ThePapersPlanReadsAsThePapersDesign) {
  const StudyPlan plan = StudyPlan::Load(kPaperPlan);
  EXPECT_EQ(plan.participants, 25);
  EXPECT_EQ(plan.queries_per_condition, 6);
  ASSERT_EQ(plan.tasks.size(), 2u);
  EXPECT_EQ(plan.tasks[0].name, "tabletop");
  EXPECT_EQ(plan.tasks[1].name, "navigation");
  ASSERT_EQ(plan.conditions.size(), 3u);
  EXPECT_EQ(plan.conditions[0].method, Method::kCred);
  EXPECT_EQ(plan.conditions[1].method, Method::kMbp);
  EXPECT_EQ(plan.conditions[2].method, Method::kRrDr);
  ASSERT_EQ(plan.questionnaires.size(), 2u);
  EXPECT_EQ(plan.questionnaires[0].kind, StudyQuestionnaire::Kind::kNasaTlx);
  EXPECT_EQ(plan.questionnaires[1].text,
            "It was easy to choose between the trajectories that the robot showed me");
  EXPECT_EQ(plan.questionnaires[1].points, 7);
  EXPECT_EQ(NasaTlxScales().size(), 6u);

  // The paper's weights, in the domains' feature order, unit length.
  const Eigen::VectorXd tabletop =
      plan.InstructedWeights(0, {"fruit", "accessories", "electronics", "length"});
  EXPECT_TRUE(tabletop.isApprox(Eigen::Vector4d(-0.1, -0.1, -2.0, -1.0).normalized(), 1e-15));
  Eigen::VectorXd nav(5);
  nav << -1.0, -0.1, -2.0, -5.0, -0.1;
  EXPECT_TRUE(plan.InstructedWeights(1, {"length", "paved", "grass", "asphalt", "concrete"})
                  .isApprox(nav.normalized(), 1e-15));
  // Another order of the same names maps by name; other names are refused.
  const Eigen::VectorXd reordered =
      plan.InstructedWeights(0, {"length", "electronics", "accessories", "fruit"});
  EXPECT_DOUBLE_EQ(reordered[0], tabletop[3]);
  EXPECT_THROW(plan.InstructedWeights(0, {"fruit", "accessories", "electronics"}), InvalidArgument);
  EXPECT_THROW(plan.InstructedWeights(0, {"fruit", "accessories", "electronics", "width"}),
               InvalidArgument);

  // It round-trips through JSON.
  const StudyPlan again = StudyPlan::FromJson(plan.ToJson());
  EXPECT_EQ(again.ToJson(), plan.ToJson());
  // The paper's 30 environments a query; the key is written only when a plan
  // sets another number, so a study stored before it existed keeps its text.
  EXPECT_EQ(plan.environment_evaluations, 30);
  EXPECT_FALSE(plan.ToJson().contains("environment_evaluations"));
}

TEST(StudyPlanTest, APlanMaySetTheEnvironmentsEachQueryEvaluates) {
  nlohmann::json j = StudyPlan::Load(kPaperPlan).ToJson();
  j["environment_evaluations"] = 10;
  const StudyPlan plan = StudyPlan::FromJson(j);
  EXPECT_EQ(plan.environment_evaluations, 10);
  EXPECT_EQ(plan.ToJson().at("environment_evaluations"), 10);
  EXPECT_EQ(StudyPlan::FromJson(plan.ToJson()).environment_evaluations, 10);
}

TEST(StudyPlanTest, APlanMayFixBayesianOptimisationsBatchAndInitialEnvironments) {
  // Left out, they are the runner's to choose for its workers (0), and the
  // plan's text has no such keys.
  const StudyPlan paper = StudyPlan::Load(kPaperPlan);
  EXPECT_EQ(paper.bo_batch, 0);
  EXPECT_EQ(paper.bo_init_points, 0);
  EXPECT_FALSE(paper.ToJson().contains("bo_batch"));
  EXPECT_FALSE(paper.ToJson().contains("bo_init_points"));
  nlohmann::json j = paper.ToJson();
  j["bo_batch"] = 4;
  j["bo_init_points"] = 2;
  const StudyPlan plan = StudyPlan::FromJson(j);
  EXPECT_EQ(plan.bo_batch, 4);
  EXPECT_EQ(plan.bo_init_points, 2);
  EXPECT_EQ(StudyPlan::FromJson(plan.ToJson()).ToJson(), plan.ToJson());
  EXPECT_EQ(plan.ToJson().at("bo_batch"), 4);
  EXPECT_EQ(plan.ToJson().at("bo_init_points"), 2);
}

TEST(StudyPlanTest, ConditionOrdersAreCounterbalanced) {
  StudyPlan plan = StudyPlan::Load(kPaperPlan);
  // Latin square: 25 participants over the 6 orders of 3 conditions, each
  // order 4 or 5 times per task, and a participant's two tasks differ.
  for (int task = 0; task < 2; ++task) {
    std::map<std::vector<int>, int> seen;
    for (int p = 0; p < plan.participants; ++p) {
      const auto order = plan.ConditionOrder(p, task);
      ASSERT_TRUE(IsPermutation(order, 3));
      ++seen[order];
      EXPECT_EQ(order, plan.ConditionOrder(p, task));
      if (task == 1) {
        EXPECT_NE(order, plan.ConditionOrder(p, 0));
      }
    }
    EXPECT_EQ(seen.size(), 6u);
    for (const auto& [order, count] : seen) EXPECT_TRUE(count == 4 || count == 5) << count;
  }
  // Random: reproducible from the seed, every order drawn, roughly evenly.
  plan.counterbalancing = StudyPlan::Counterbalancing::kRandom;
  std::map<std::vector<int>, int> drawn;
  for (int p = 0; p < 600; ++p) {
    const auto order = plan.ConditionOrder(p, 0);
    ASSERT_TRUE(IsPermutation(order, 3));
    EXPECT_EQ(order, plan.ConditionOrder(p, 0));
    ++drawn[order];
  }
  EXPECT_EQ(drawn.size(), 6u);
  for (const auto& [order, count] : drawn) EXPECT_NEAR(count, 100, 40);
  StudyPlan other = plan;
  other.seed += 1;
  int differ = 0;
  for (int p = 0; p < 20; ++p) differ += other.ConditionOrder(p, 0) != plan.ConditionOrder(p, 0);
  EXPECT_GT(differ, 5);
  EXPECT_THROW(plan.ConditionOrder(0, 2), InvalidArgument);
  EXPECT_THROW(plan.ConditionOrder(-1, 0), InvalidArgument);
}

TEST(StudyPlanTest, BadPlansAreRefusedNamingWhatIsWrong) {
  const nlohmann::json good = StudyPlan::Load(kPaperPlan).ToJson();
  const auto expect_error = [](nlohmann::json j, const std::string& words) {
    try {
      StudyPlan::FromJson(j);
      ADD_FAILURE() << "expected an error mentioning '" << words << "'";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  nlohmann::json j = good;
  j.erase("participants");
  expect_error(j, "participants");
  j = good;
  j["participants"] = 0;
  expect_error(j, "participants");
  j = good;
  j["counterbalancing"] = "alphabetical";
  expect_error(j, "counterbalancing");
  j = good;
  j["conditions"][1]["method"] = "BEST";
  expect_error(j, "BEST");
  j = good;
  j["conditions"][1]["name"] = "CRED";
  expect_error(j, "unique");
  j = good;
  j["tasks"][0]["instructed_w"]["fruit"] = "a lot";
  expect_error(j, "tasks.tabletop");
  j = good;
  for (auto& [feature, weight] : j["tasks"][0]["instructed_w"].items()) weight = 0.0;
  expect_error(j, "all zeros");
  j = good;
  j["questionnaires"][1]["text"] = "";
  expect_error(j, "needs a text");
  j = good;
  j["questionnaires"][1]["points"] = 1;
  expect_error(j, "points");
  j = good;
  j["tasks"] = nlohmann::json::array();
  expect_error(j, "at least one task");
  for (const nlohmann::json& bad : {nlohmann::json(0), nlohmann::json(1001), nlohmann::json("many")}) {
    j = good;
    j["environment_evaluations"] = bad;
    expect_error(j, "environment_evaluations");
  }
  for (const char* key : {"bo_batch", "bo_init_points"}) {
    // More than the 30 environments a query evaluates, negative, not a count.
    for (const nlohmann::json& bad : {nlohmann::json(31), nlohmann::json(-1), nlohmann::json(2.5)}) {
      j = good;
      j[key] = bad;
      expect_error(j, key);
    }
  }

  const testing::TempDir dir("cred_study_plan_test");
  EXPECT_THROW(StudyPlan::Load(dir.File("missing.json")), InvalidArgument);
  std::ofstream(dir.File("broken.json")) << "{\"name\": ";
  try {
    StudyPlan::Load(dir.File("broken.json"));
    ADD_FAILURE() << "expected an error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cred
