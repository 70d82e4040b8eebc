// `cred study` as a lab runs it (docs/study.md), on tests/data/study-small.json
// (both tasks, three conditions, two queries each):
// * three people take part through the real page in headless Chromium
//   (tests/browser.h): consent with and without an id, a refused id, the
//   instructions, every query, every questionnaire, the end; then the
//   database is read;
// * a study of simulated participants killed (SIGKILL) in the middle of a
//   session and run again ends with exactly the data of a run never killed.
// The browser test is skipped (with the reason) only where Chromium cannot start.

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <regex>
#include <set>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/study_store.h"
#include "tests/browser.h"

namespace cred {
namespace {

using testing::Browser;
using testing::ChildProcess;

const std::string kCred = std::string(CRED_BINARY_DIR) + "/tools/cred";
const std::string kPlan = std::string(CRED_SOURCE_DIR) + "/tests/data/study-small.json";

class StudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("cred_study_") + ::testing::UnitTest::GetInstance()->current_test_info()->name() +
            "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<ChildProcess> Study(const std::string& db, const std::vector<std::string>& extra,
                                      const std::string& log) {
    std::vector<std::string> argv = {kCred, "study", "--plan", kPlan, "--db", (dir_ / db).string(),
                                     "--workers", "2"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<ChildProcess>(argv, (dir_ / log).string());
  }

  std::filesystem::path dir_;
};

// Waits until a new step of `kind` (not the one with id `last`) is on the
// page; returns its id.
std::string WaitForStep(Browser& browser, ChildProcess& cred, const std::string& kind,
                        const std::string& last) {
  const std::string visible =
      "(() => { const s = document.querySelector('#step'); return !s.classList.contains('hidden') "
      "&& s.dataset.kind === '" + kind + "' && s.dataset.id !== '" + last + "'; })()";
  EXPECT_TRUE(browser.WaitFor(visible, 180000))
      << "no " << kind << " step appeared; cred study says:\n" << cred.Output();
  return browser.Run("return document.querySelector('#step').dataset.id;").get<std::string>();
}

void ExpectNoMethodNamed(Browser& browser) {
  const std::string text = browser.Run("return document.body.innerText;").get<std::string>();
  for (const char* method : {"CRED", "MBP", "RR-DR"}) {
    EXPECT_EQ(text.find(method), std::string::npos) << "the page names a method: " << text;
  }
}

void Type(Browser& browser, const std::string& css, const std::string& text) {
  browser.Click(css);
  for (const char c : text) browser.Key(std::string(1, c));
}

TEST_F(StudyTest, ThreePeopleTakeTheWholeStudyInChromium) {
  std::string why;
  std::unique_ptr<Browser> browser = Browser::Start(&why);
  if (!browser) GTEST_SKIP() << why;
  auto cred = Study("study.db", {"--web-port", "0", "--step-timeout-s", "300"}, "study.log");
  const std::regex address("answer at (http://127\\.0\\.0\\.1:[0-9]+/)");
  std::string url;
  for (int i = 0; i < 600 && url.empty(); ++i) {
    std::smatch m;
    const std::string out = cred->Output();
    if (std::regex_search(out, m, address)) url = m[1];
    if (cred->Wait(0) >= 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_FALSE(url.empty()) << "cred study printed no page address:\n" << cred->Output();
  browser->Go(url);

  const StudyPlan plan = StudyPlan::Load(kPlan);
  const int num_items = 7;  // the six NASA-TLX scales and the ease item
  // What each participant rated: [participant][questionnaire k][item j].
  std::vector<std::vector<std::vector<int>>> rated(3);
  const std::vector<std::string> ids = {"", "alice", ""};
  std::string last;
  for (int p = 0; p < 3; ++p) {
    SCOPED_TRACE("participant " + std::to_string(p + 1));
    last = WaitForStep(*browser, *cred, "consent", last);
    ExpectNoMethodNamed(*browser);
    if (p == 2) {
      // Someone gives the id of a participant who has finished: refused, with the reason.
      Type(*browser, "#participant-id", "alice");
      browser->Click("#step-submit");
      last = WaitForStep(*browser, *cred, "consent", last);
      EXPECT_NE(browser->Run("return document.querySelector('#step .step-error').textContent;")
                    .get<std::string>()
                    .find("already completed"),
                std::string::npos);
    }
    if (!ids[p].empty()) Type(*browser, "#participant-id", ids[p]);
    browser->Click("#step-submit");
    for (size_t t = 0; t < plan.tasks.size(); ++t) {
      last = WaitForStep(*browser, *cred, "instructions", last);
      EXPECT_NE(browser->Run("return document.querySelector('#step').innerText;")
                    .get<std::string>()
                    .find(plan.tasks[t].instructions),
                std::string::npos);
      // An assigned id is told, so a participant who stops can come back.
      EXPECT_NE(browser->Run("return document.querySelector('#step').innerText;")
                    .get<std::string>()
                    .find(std::string("participant id is ") + (p == 1 ? "alice" : p == 0 ? "P01" : "P03")),
                std::string::npos);
      browser->Click("#step-submit");
      for (size_t c = 0; c < plan.conditions.size(); ++c) {
        for (int k = 1; k <= plan.queries_per_condition; ++k) {
          ASSERT_TRUE(browser->WaitFor(
              "!document.querySelector('#query').classList.contains('hidden') && "
              "document.querySelector('#query').dataset.round === '" + std::to_string(k) +
                  "' && !document.querySelector('#choose-a').disabled",
              180000))
              << "query " << k << " never appeared; cred study says:\n" << cred->Output();
          ExpectNoMethodNamed(*browser);
          browser->Click(k % 2 == 1 ? "#choose-a" : "#choose-b");
        }
        last = WaitForStep(*browser, *cred, "questionnaire", last);
        ExpectNoMethodNamed(*browser);
        // A form sent incomplete is refused on the page and sends nothing.
        browser->Click("#step-submit");
        EXPECT_NE(browser->Run("return document.querySelector('#message').textContent;")
                      .get<std::string>()
                      .find("answer every question"),
                  std::string::npos);
        std::vector<int> values;
        for (int j = 0; j < num_items; ++j) {
          const int v = 1 + (p + j + static_cast<int>(3 * t + c)) % 7;
          values.push_back(v);
          browser->Click("#item-" + std::to_string(j) + "-" + std::to_string(v));
        }
        rated[p].push_back(values);
        browser->Click("#step-submit");
      }
    }
    last = WaitForStep(*browser, *cred, "end", last);
    browser->Click("#step-submit");
  }
  EXPECT_TRUE(browser->WaitFor("document.body.dataset.ended === '1'", 60000));
  ASSERT_EQ(cred->Wait(60000), 0) << cred->Output();

  // The database holds the whole study as the participants gave it.
  const StudyStore store = StudyStore::OpenReadOnly((dir_ / "study.db").string());
  const auto participants = store.ListParticipants("study-small");
  ASSERT_EQ(participants.size(), 3u);
  const std::vector<std::string> labels = {"P01", "alice", "P03"};
  for (int p = 0; p < 3; ++p) {
    SCOPED_TRACE("participant " + labels[p]);
    EXPECT_EQ(participants[p].index, p);
    EXPECT_EQ(participants[p].label, labels[p]);
    EXPECT_FALSE(participants[p].simulated);
    EXPECT_TRUE(participants[p].completed);
    const auto steps = store.LoadSteps("study-small", p);
    ASSERT_EQ(steps.size(), plan.Steps(p).size());
    int questionnaire = 0;
    const auto answers = store.LoadAnswers("study-small", p);
    for (const StudyStep& step : steps) {
      EXPECT_TRUE(step.done()) << "step " << step.step;
      if (step.kind == StudyStepPlan::Kind::kSession) {
        // The session of the condition the counterbalancing gave.
        const auto session = store.sessions().LoadSession(step.session_id);
        ASSERT_TRUE(session.has_value()) << step.session_id;
        EXPECT_EQ(session->status, SessionStatus::kCompleted);
        EXPECT_EQ(session->method, step.condition);
        const auto rounds = store.sessions().LoadRounds(step.session_id);
        ASSERT_EQ(rounds.size(), 2u);
        EXPECT_EQ(rounds[0].answer, 1);
        EXPECT_EQ(rounds[1].answer, -1);
        EXPECT_EQ(rounds[0].answer_source, "web");
        EXPECT_TRUE(rounds[1].accuracy.has_value());  // against the instructed w
        // The plan's 10 environments a query, not the default 30.
        const nlohmann::json generator = nlohmann::json::parse(session->config_json)["generator"];
        EXPECT_EQ(generator["environment_evaluations"], 10);
        // And its BO batch and random environments, not the ones cred study
        // would choose for 2 workers (8 and 5).
        EXPECT_EQ(generator["bo_batch"], 4);
        EXPECT_EQ(generator["bo_init_points"], 2);
        if (step.condition == "CRED") {
          EXPECT_EQ(rounds[0].environments_evaluated, 10) << step.session_id;
        }
      }
      if (step.kind == StudyStepPlan::Kind::kQuestionnaire) {
        std::vector<int> stored;
        for (const QuestionnaireAnswer& a : answers) {
          if (a.task == step.task && a.condition == step.condition) stored.push_back(a.value);
        }
        ASSERT_EQ(stored.size(), static_cast<size_t>(num_items));
        std::multiset<int> want(rated[p][questionnaire].begin(), rated[p][questionnaire].end());
        EXPECT_EQ(std::multiset<int>(stored.begin(), stored.end()), want);
        ++questionnaire;
      }
    }
    const auto orders = store.ConditionOrders("study-small", p);
    for (size_t t = 0; t < plan.tasks.size(); ++t) {
      for (size_t i = 0; i < plan.conditions.size(); ++i) {
        EXPECT_EQ(orders[t][i], plan.conditions[plan.ConditionOrder(p, t)[i]].name);
      }
    }
  }
}

// Every value a study's analysis reads, per session and questionnaire.
std::string Contents(const StudyStore& store) {
  std::string out;
  for (const StudyParticipant& p : store.ListParticipants("study-small")) {
    out += p.label + (p.completed ? " completed" : " running") + " beta " + std::to_string(*p.beta) + "\n";
    for (const StudyStep& step : store.LoadSteps("study-small", p.index)) {
      out += " step " + std::to_string(step.step) + (step.done() ? " done" : " open") + "\n";
      if (step.kind != StudyStepPlan::Kind::kSession) continue;
      for (const RoundRecord& r : store.sessions().LoadRounds(step.session_id)) {
        char line[256];
        std::snprintf(line, sizeof line, "  %s round %d answer %d info %.12g accuracy %.12g\n",
                      step.session_id.c_str(), r.round, r.answer, r.info_gain, r.accuracy.value_or(-9));
        out += line;
      }
    }
    for (const QuestionnaireAnswer& a : store.LoadAnswers("study-small", p.index)) {
      out += " " + a.task + "/" + a.condition + "/" + a.questionnaire + "/" + a.item + " = " +
             std::to_string(a.value) + "\n";
    }
  }
  return out;
}

TEST_F(StudyTest, AKilledStudyResumesWithTheDataOfOneNeverKilled) {
  auto reference = Study("reference.db", {"--simulated", "3", "--quiet"}, "reference.log");
  ASSERT_EQ(reference->Wait(600000), 0) << reference->Output();

  // Killed in the middle of participant S02's first session...
  auto killed = Study("resumed.db", {"--simulated", "3", "--quiet"}, "killed.log");
  bool mid_session = false;
  for (int i = 0; i < 6000 && !mid_session; ++i) {
    mid_session = killed->Output().find("S02 round 1:") != std::string::npos;
    if (killed->Wait(0) >= 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(mid_session) << killed->Output();
  killed->Signal(SIGKILL);
  killed->Wait(10000);
  {
    const StudyStore store = StudyStore::OpenReadOnly((dir_ / "resumed.db").string());
    const auto participants = store.ListParticipants("study-small");
    ASSERT_EQ(participants.size(), 2u);
    EXPECT_TRUE(participants[0].completed);
    EXPECT_FALSE(participants[1].completed);
  }
  // ...then run again: it resumes S02 at the round after the last stored one.
  auto resumed = Study("resumed.db", {"--simulated", "3", "--quiet"}, "resumed.log");
  ASSERT_EQ(resumed->Wait(600000), 0) << resumed->Output();
  EXPECT_NE(resumed->Output().find("S02 (simulated"), std::string::npos) << resumed->Output();
  EXPECT_NE(resumed->Output().find("resuming"), std::string::npos) << resumed->Output();
  EXPECT_EQ(resumed->Output().find("Participant S01"), std::string::npos)
      << "a completed participant was run again:\n" << resumed->Output();

  const StudyStore a = StudyStore::OpenReadOnly((dir_ / "reference.db").string());
  const StudyStore b = StudyStore::OpenReadOnly((dir_ / "resumed.db").string());
  EXPECT_EQ(Contents(a), Contents(b));
  EXPECT_EQ(b.sessions().ListSessions().size(), 3u * 6u);
  EXPECT_EQ(b.sessions().CheckIntegrity(), "ok");
  // A finished study run again does nothing and says so.
  auto again = Study("resumed.db", {"--simulated", "3", "--quiet"}, "again.log");
  ASSERT_EQ(again->Wait(60000), 0) << again->Output();
  EXPECT_NE(again->Output().find("0 participants finished in this run"), std::string::npos)
      << again->Output();
  EXPECT_EQ(Contents(StudyStore::OpenReadOnly((dir_ / "resumed.db").string())), Contents(a));
}

}  // namespace
}  // namespace cred
