// cred-report --study on a small study database made with the real stores:
// the paper's plan, six participants with every step done and a seventh who
// stopped early, sessions with accuracies, NASA-TLX and ease answers. The
// expected medians and signed-rank p-values are worked by hand (below).

#include <sys/wait.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/study_store.h"
#include "common/testing/temp_dir.h"

namespace cred {
namespace {

const std::string kPaperPlan = std::string(CRED_SOURCE_DIR) + "/deploy/studies/cred-paper.json";

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs the built cred-report with args; its exit status, stdout in *out and stderr in *err.
int RunReport(const std::string& args, const testing::TempDir& dir, std::string* out,
              std::string* err) {
  const std::string exe = std::string(CRED_BINARY_DIR) + "/tools/cred-report";
  EXPECT_TRUE(std::filesystem::exists(exe)) << exe << " is missing: build the cred-report target";
  const std::string command = "'" + exe + "' " + args + " > '" + dir.File("stdout") + "' 2> '" +
                              dir.File("stderr") + "'";
  const int status = std::system(command.c_str());
  *out = ReadText(dir.File("stdout"));
  *err = ReadText(dir.File("stderr"));
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The six NASA-TLX scales with the given sum (each 1..7).
std::vector<int> TlxScalesSumming(int sum) {
  std::vector<int> scales(6, sum / 6);
  for (int i = 0; i < sum % 6; ++i) ++scales[static_cast<size_t>(i)];
  return scales;
}

struct Answers {
  double accuracy = 0;  // the last round's; < -1: the session has no rounds
  int tlx_sum = 0;      // 0: not answered; < 0: five scales only
  int ease = 0;         // 0: not answered
};

void StoreSession(StudyStore& store, const std::string& id, const std::string& method,
                  double accuracy) {
  SessionRecord s;
  s.id = id;
  s.domain = "tabletop";
  s.method = method;
  s.seed = 7;
  s.feature_names = {"a", "b", "c"};
  s.theta_dim = 2;
  s.num_rounds = 2;
  s.true_w = Eigen::Vector3d(-0.5, -0.1, -0.86);
  s.started_utime = 1000;
  store.sessions().UpsertSession(s);
  if (accuracy < -1) return;
  for (int round = 1; round <= 2; ++round) {
    RoundRecord r;
    r.session_id = id;
    r.round = round;
    r.method = method;
    r.theta = Eigen::Vector2d(0.25 * round, 0.5);
    r.a.features = Eigen::Vector3d(0.1 * round, 0.3, 0.0);
    r.b.features = Eigen::Vector3d(0.2, 0.1 * round, -0.5);
    r.a.note = r.b.note = "not recorded";
    r.info_gain = 0.5;
    r.answer = 1;
    r.belief_mean = Eigen::Vector3d(-0.3, 0.01 * round, 0.2);
    // Only the last round's accuracy is the condition's.
    r.accuracy = round == 2 ? accuracy : 0.0;
    r.utime = 2000 + round;
    store.sessions().CommitRound(r, {});
  }
}

// Enrols participant p and does their steps with answers[task][condition]
// (condition in the plan's order); finish: mark every step and the participant done.
void Participate(StudyStore& store, const StudyPlan& plan, int p, bool simulated,
                 const std::vector<std::vector<Answers>>& answers, bool finish) {
  StudyParticipant participant;
  participant.index = p;
  participant.label = "P0" + std::to_string(p + 1);
  participant.simulated = simulated;
  if (simulated) {
    participant.beta = 2.5;
    participant.questionnaire_rule = "rule";
  }
  participant.started_utime = 1000;
  const std::vector<StudyStep> steps =
      StudyStepsFor(plan, p, [&](const std::string& task, const std::string& condition) {
        return participant.label + "-" + task + "-" + condition;
      });
  store.EnrollParticipant("study", participant, ConditionOrderNames(plan, p), steps);
  const std::vector<StudyStepPlan> plan_steps = plan.Steps(p);
  for (size_t i = 0; i < steps.size(); ++i) {
    const StudyStepPlan& s = plan_steps[i];
    std::vector<QuestionnaireAnswer> given;
    if (s.kind == StudyStepPlan::Kind::kSession) {
      StoreSession(store, steps[i].session_id, plan.conditions[s.condition].name,
                   answers[s.task][s.condition].accuracy);
    } else if (s.kind == StudyStepPlan::Kind::kQuestionnaire) {
      const Answers& a = answers[s.task][s.condition];
      if (a.tlx_sum != 0) {
        const std::vector<int> scales = TlxScalesSumming(std::abs(a.tlx_sum));
        const size_t count = a.tlx_sum < 0 ? 5 : 6;
        for (size_t k = 0; k < count; ++k) {
          given.push_back({steps[i].task, steps[i].condition, "tlx", NasaTlxScales()[k],
                           scales[k], 3000});
        }
      }
      if (a.ease != 0) given.push_back({steps[i].task, steps[i].condition, "ease", "rating", a.ease, 3000});
    }
    if (finish) store.FinishStep("study", p, static_cast<int>(i), 3000 + static_cast<int64_t>(i), given);
  }
  if (finish) store.FinishParticipant("study", p, 9000);
}

TEST(CredReportStudyTest, MediansSignedRankTestsAndBoxPlotsFromAStudyDatabase) {
  testing::TempDir dir("cred_report_study");
  const StudyPlan plan = StudyPlan::Load(kPaperPlan);
  ASSERT_EQ(plan.conditions.size(), 3u);  // CRED, MBP, RR-DR
  ASSERT_EQ(plan.tasks.size(), 2u);       // tabletop, navigation
  // Tabletop, per participant: reward correlation, TLX sum, ease for CRED, MBP, RR-DR.
  //   CRED − MBP accuracy: 0.4, 0.19, 0.55, 0.07, 0.52, 0.09, all > 0: W+ = 21,
  //     p = 2 · 1/64 = 0.03125 (R: wilcox.test(paired = TRUE) gives V = 21, p = 0.03125).
  //   CRED − RR-DR: 0.3, −0.1, 0.2, 0.4, −0.05, 0.15: ranks of the negatives 2 and 1,
  //     W+ = 18, p = 2 · P(W− ≤ 3) = 2 · 5/64 = 0.15625 (R: V = 18, p = 0.1562).
  //   MBP − RR-DR: −0.1, −0.29, −0.35, 0.33, −0.57, 0.06: W+ = 1 + 4 = 5,
  //     p = 2 · P(W+ ≤ 5) = 2 · 10/64 = 0.3125.
  //   Holm: 3 · 0.03125 = 0.09375; max(0.09375, 2 · 0.15625) = 0.3125; 0.3125.
  //   TLX sums CRED − MBP: 3, −3, 6, 1, 5, 0: the zero dropped, n = 5, midranks 1, 2.5,
  //     2.5, 4, 5; W+ = 12.5, p = 2 · P(W− ≤ 2.5) = 2 · 4/32 = 0.25. The means' doubles
  //     (13/6 − 10/6 ≠ −(9/6 − 12/6)) would break the tie and give 0.1875 or 0.3125.
  const std::vector<double> cred = {0.9, 0.8, 0.95, 0.7, 0.85, 0.6};
  const std::vector<double> mbp = {0.5, 0.61, 0.4, 0.63, 0.33, 0.51};
  const std::vector<double> rr_dr = {0.6, 0.9, 0.75, 0.3, 0.9, 0.45};
  const std::vector<int> cred_tlx = {13, 9, 20, 15, 12, 8}, mbp_tlx = {10, 12, 14, 14, 7, 8};
  const std::vector<int> cred_ease = {6, 5, 7, 6, 5, 6}, mbp_ease = {4, 4, 5, 6, 3, 4},
                         rr_dr_ease = {5, 5, 6, 4, 4, 5};
  {
    StudyStore store = StudyStore::Open(dir.File("study.db"));
    store.UpsertStudy("study", plan, 1);
    for (int p = 0; p < 6; ++p) {
      const size_t i = static_cast<size_t>(p);
      // Navigation: only the ease item, from the first three (RR-DR none).
      const int nav_ease = p < 3 ? 7 - p : 0;
      Participate(store, plan, p, /*simulated=*/p >= 4,
                  {{{cred[i], cred_tlx[i], cred_ease[i]},
                    {mbp[i], mbp_tlx[i], mbp_ease[i]},
                    {rr_dr[i], 0, rr_dr_ease[i]}},
                   {{-2, 0, nav_ease}, {-2, 0, nav_ease > 0 ? nav_ease - 2 : 0}, {-2, 0, 0}}},
                  /*finish=*/true);
    }
    // The seventh: sessions without rounds and a TLX of five scales: no value anywhere.
    Participate(store, plan, 6, /*simulated=*/true,
                {{{-2, -20, 0}, {-2, -20, 0}, {-2, -20, 0}}, {{-2, 0, 0}, {-2, 0, 0}, {-2, 0, 0}}},
                /*finish=*/true);
  }
  const std::string out = dir.File("report");
  std::string stdout_text, err;
  ASSERT_EQ(RunReport("--study --db '" + dir.File("study.db") + "' -o '" + out + "'", dir,
                      &stdout_text, &err),
            0)
      << err;
  const std::string md = ReadText(out + ".md");
  const auto has = [&](const std::string& text) {
    EXPECT_NE(md.find(text), std::string::npos) << "no '" << text << "' in\n" << md;
  };
  has("7 participants (7 completed, 3 simulated; planned 25)");
  has("**Simulated participants**");
  has("R's quantile type 7");
  has("## Task: tabletop");
  // Type 7 on 6 values: median halfway between the 3rd and 4th, quartiles at h = 1.25 and 3.75.
  has("| reward correlation | CRED | 6 | 0.825 | 0.725–0.887 |");  // q3 = 0.85 + 0.75 · 0.05
  has("| raw TLX | CRED | 6 | 2.083 | 1.625–2.417 |");  // sums 12.5, 9.75, 14.5 over 6
  has("| raw TLX | MBP | 6 | 1.833 | 1.417–2.250 |");   // sums 11, 8.5, 13.5 over 6
  has("| raw TLX | RR-DR | 0 | — | — |");
  has("| ease | CRED | 6 | 6.000 | 5.250–6.000 |");
  has("| ease | MBP | 6 | 4.000 | 4.000–4.750 |");
  has("| reward correlation | CRED vs MBP | 6 | 6 | 21.0 | 0.0312 | 0.0938 |");
  has("| reward correlation | CRED vs RR-DR | 6 | 6 | 18.0 | 0.1562 | 0.3125 |");
  has("| reward correlation | MBP vs RR-DR | 6 | 6 | 5.0 | 0.3125 | 0.3125 |");
  has("| raw TLX | CRED vs MBP | 6 | 5 | 12.5 | 0.2500 | 0.2500 |");
  // Navigation: ease from three participants in two conditions; the rest left out.
  has("## Task: navigation");
  has("| ease | CRED | 3 | 6.000 | 5.500–6.500 |");
  has("| ease | RR-DR | 0 | — | — |");
  has("| ease | CRED vs MBP | 3 | 3 | 6.0 | 0.2500 | 0.2500 |");  // all +2: 2 · 1/8
  has("No data for reward correlation: left out.");
  has("No data for raw TLX: left out.");
  EXPECT_NE(stdout_text.find("7 participants (3 simulated)"), std::string::npos) << stdout_text;
  // The pictures, and nothing left of the temporary files.
  const std::string png = ReadText(out + ".png");
  ASSERT_GT(png.size(), 8u) << err;
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::string svg = ReadText(out + ".svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("simulated participants"), std::string::npos);
  EXPECT_NE(svg.find("tabletop: reward correlation"), std::string::npos);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(name.find("report.plot-"), std::string::npos) << name;
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
  }

  // Two studies in one file: --study-id is needed, and names one of them.
  {
    StudyStore store = StudyStore::Open(dir.File("study.db"));
    store.UpsertStudy("other", plan, 2);
  }
  EXPECT_EQ(RunReport("--study --db '" + dir.File("study.db") + "' -o '" + out + "2' --table-only",
                      dir, &stdout_text, &err),
            2);
  EXPECT_NE(err.find("holds 2 studies (study, other): choose one with --study-id"),
            std::string::npos)
      << err;
  EXPECT_EQ(RunReport("--study --db '" + dir.File("study.db") + "' --study-id nope -o '" + out +
                          "2'",
                      dir, &stdout_text, &err),
            2);
  EXPECT_NE(err.find("has no study 'nope'"), std::string::npos) << err;
  EXPECT_EQ(RunReport("--study --db '" + dir.File("study.db") + "' --study-id other -o '" + out +
                          "2' --table-only",
                      dir, &stdout_text, &err),
            0)
      << err;
  EXPECT_NE(ReadText(out + "2.md").find("0 participants"), std::string::npos);
}

}  // namespace
}  // namespace cred
