// The web collector as a participant uses it: `cred run --user web` on each
// domain, its page in headless Chromium (tests/browser.h), answered by
// clicks and keys, with a reload, a double click, an answer from a second
// tab and a stale answer in the middle; then the session database is read.
// Skipped (with the reason) only where Chromium cannot start.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>

#include "common/session_store.h"
#include "domains/tabletop/offscreen_render.h"
#include "tests/browser.h"

namespace cred {
namespace {

using testing::Browser;
using testing::ChildProcess;

const std::string kCred = std::string(CRED_BINARY_DIR) + "/tools/cred";

struct DomainCase {
  std::string domain;
  std::vector<std::string> extra_flags;  // keeps the slow domains' rounds short
  int round_timeout_ms;
};

class WebCollectorTest : public ::testing::TestWithParam<DomainCase> {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("cred_web_" + GetParam().domain + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Starts the session and returns the page's address.
  std::string StartSession(int rounds) {
    std::vector<std::string> argv = {kCred,         "run",          "--domain",
                                     GetParam().domain, "--user",   "web",
                                     "--web-port",  "0",            "--rounds",
                                     std::to_string(rounds), "--seed", "3",
                                     "--session-id", "web-" + GetParam().domain,
                                     "--db",        (dir_ / "session.db").string(),
                                     "--deadline-s", "120"};
    argv.insert(argv.end(), GetParam().extra_flags.begin(), GetParam().extra_flags.end());
    cred_ = std::make_unique<ChildProcess>(argv, (dir_ / "cred.log").string());
    const std::regex address("answers at (http://127\\.0\\.0\\.1:[0-9]+/)");
    for (int i = 0; i < 600; ++i) {
      std::smatch m;
      const std::string out = cred_->Output();
      if (std::regex_search(out, m, address)) return m[1];
      if (cred_->Wait(0) >= 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << "cred run printed no page address:\n" << cred_->Output();
    return "";
  }

  // Waits until round k's pictures are on the page and answerable.
  void WaitForRound(Browser& browser, int k) {
    ASSERT_TRUE(browser.WaitFor("document.querySelector('#query').dataset.round === '" +
                                    std::to_string(k) + "' && !document.querySelector('#choose-a').disabled",
                                GetParam().round_timeout_ms))
        << "round " << k << " never appeared; cred run says:\n" << cred_->Output();
  }

  std::filesystem::path dir_;
  std::unique_ptr<ChildProcess> cred_;
};

TEST_P(WebCollectorTest, APersonAnswersAWholeSessionInChromium) {
  std::string why;
  std::unique_ptr<Browser> browser = Browser::Start(&why);
  if (!browser) GTEST_SKIP() << why;
  constexpr int kRounds = 5;
  const std::string url = StartSession(kRounds);
  ASSERT_FALSE(url.empty());
  browser->Go(url);

  // Round 1: a click on A. The page says where the participant is, shows
  // both trajectories (A in A's panel, B in B's) and never the method.
  WaitForRound(*browser, 1);
  EXPECT_EQ(browser->Run("return document.querySelector('#progress').textContent;"),
            "Round 1 of " + std::to_string(kRounds));
  EXPECT_EQ(browser->Run("return !!document.querySelector('#drawing-a svg #trajectory-A') && "
                         "!document.querySelector('#drawing-a svg #trajectory-B') && "
                         "!!document.querySelector('#drawing-b svg #trajectory-B') && "
                         "!document.querySelector('#drawing-b svg #trajectory-A');"),
            true);
  const std::string text = browser->Run("return document.body.innerText;").get<std::string>();
  for (const char* method : {"CRED", "MBP", "RR-", "CR-DR"}) {
    EXPECT_EQ(text.find(method), std::string::npos) << "the page names the method: " << text;
  }
  const char* shots = std::getenv("CRED_SCREENSHOT_DIR");
  if (shots) browser->Screenshot(std::string(shots) + "/web-collector-" + GetParam().domain + ".png");
  // Tabletop: the MuJoCo picture of each path follows the drawings (where
  // EGL works, as it does with Debian's Mesa).
  if (GetParam().domain == "tabletop" && OffscreenRenderer::Available()) {
    EXPECT_TRUE(browser->WaitFor(
        "[...document.querySelectorAll('#picture-a img, #picture-b img')].filter(i => i.complete && "
        "i.naturalWidth > 0).length === 2",
        30000))
        << "the rendered pictures never appeared";
    if (shots) {
      browser->Run("document.querySelector('#picture-a').scrollIntoView();");
      browser->Screenshot(std::string(shots) + "/web-collector-tabletop-pictures.png");
      browser->Run("window.scrollTo(0, 0);");
    }
  }
  browser->Click("#choose-a");

  // Round 2: the B key.
  WaitForRound(*browser, 2);
  browser->Key("b");

  // Round 3: a reload shows the open round again; then a double click
  // answers it once.
  WaitForRound(*browser, 3);
  browser->Refresh();
  WaitForRound(*browser, 3);
  browser->DoubleClick("#choose-b");

  // Round 4: a second tab answers B first; this page's A is then refused
  // with a message, and a stale answer (round 1) is refused too.
  WaitForRound(*browser, 4);
  // (WebDriver waits for a returned promise.)
  const nlohmann::json other_tab = browser->Run(R"js(return (async () => {
    const r = await fetch('/api/answer', {method: 'POST', body: JSON.stringify({round: 4, choice: 'B', response_ms: 10})});
    return r.status; })();)js");
  EXPECT_EQ(other_tab, 200);
  const nlohmann::json stale = browser->Run(R"js(return (async () => {
    const r = await fetch('/api/answer', {method: 'POST', body: JSON.stringify({round: 1, choice: 'A', response_ms: 10})});
    return [r.status, (await r.json()).error]; })();)js");
  EXPECT_EQ(stale[0], 409);
  EXPECT_NE(stale[1].get<std::string>().find("not open"), std::string::npos) << stale.dump();
  // This page still holds round 4 unanswered: its own answer path is refused
  // and says why on the page.
  const nlohmann::json message = browser->Run(R"js(return (async () => {
    await choose('A');
    return document.querySelector('#message').textContent; })();)js");
  EXPECT_NE(message.get<std::string>().find("already answered B"), std::string::npos) << message;

  // Round 5: the left-arrow key (WebDriver's code for it) answers A.
  WaitForRound(*browser, 5);
  browser->Key("\xEE\x80\x92");  // U+E012, ArrowLeft

  EXPECT_TRUE(browser->WaitFor("document.body.dataset.ended === '1'", 60000));
  EXPECT_NE(browser->Run("return document.querySelector('#end').textContent;")
                .get<std::string>()
                .find("complete"),
            std::string::npos);
  ASSERT_EQ(cred_->Wait(30000), 0) << cred_->Output();

  // The database: each round once, the answers given, the browser's times.
  SessionStore store = SessionStore::Open((dir_ / "session.db").string());
  const auto session = store.LoadSession("web-" + GetParam().domain);
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->status, SessionStatus::kCompleted);
  const auto rounds = store.LoadRounds("web-" + GetParam().domain);
  ASSERT_EQ(rounds.size(), static_cast<size_t>(kRounds));
  const int expected[kRounds] = {+1, -1, -1, -1, +1};
  for (int k = 0; k < kRounds; ++k) {
    EXPECT_EQ(rounds[k].round, k + 1);
    EXPECT_EQ(rounds[k].answer, expected[k]) << "round " << k + 1;
    EXPECT_EQ(rounds[k].answer_source, "web");
    ASSERT_TRUE(rounds[k].response_ms.has_value());
    EXPECT_GT(*rounds[k].response_ms, 0.0) << "round " << k + 1;
  }
  EXPECT_DOUBLE_EQ(*rounds[3].response_ms, 10.0);  // the second tab's
}

INSTANTIATE_TEST_SUITE_P(
    Domains, WebCollectorTest,
    ::testing::Values(DomainCase{"navigation", {}, 60000},
                      DomainCase{"tabletop", {}, 120000},
                      DomainCase{"lunar-lander", {"--evaluations", "8"}, 180000}),
    [](const ::testing::TestParamInfo<DomainCase>& info) {
      std::string name = info.param.domain;
      for (char& c : name) {
        if (c == '-') c = '_';
      }
      return name;
    });

}  // namespace
}  // namespace cred
