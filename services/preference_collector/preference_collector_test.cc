// The terminal preference collector: a person sees both options' features,
// a bad answer is asked again, and the answer typed is the one published.

#include "services/preference_collector/preference_collector.h"

#include <gtest/gtest.h>

#include <chrono>
#include <sstream>
#include <thread>

#include "services/wire/channels.h"

namespace cred {
namespace {

session_start_t Start(HeaderStamper& stamper) {
  session_start_t s{};
  s.header = stamper.Make("terminal-session", 0);
  s.domain = "navigation";
  s.method = "CRED";
  s.config_json = "{}";
  s.num_rounds = 1;
  s.num_features = 2;
  s.feature_names = {"length", "grass"};
  s.feature_units = {"km", ""};
  s.theta_dim = 1;
  s.has_true_w = false;
  s.true_w = {0.0, 0.0};
  return s;
}

query_t Query(HeaderStamper& stamper) {
  query_t q{};
  q.header = stamper.Make("terminal-session", 1);
  q.method = "CRED";
  q.theta_dim = 1;
  q.theta = {0.5};
  for (trajectory_t* t : {&q.a, &q.b}) {
    t->num_features = 2;
    t->reached_goal = true;
  }
  q.a.features = {1.0, 0.25};
  q.b.features = {1.5, 0.0};
  q.info_gain = 0.5;
  return q;
}

// A terminal collector reading `input`: announces a session, asks its one
// query, and returns what the collector published (waiting up to 2 s for
// it); *answered is its count of answers given.
std::vector<preference_t> AskAtTerminal(const std::string& input, std::ostringstream* out,
                                        int64_t* answered) {
  LcmTransport transport("memq://");
  std::istringstream in(input);
  PreferenceCollector::Options options;
  options.mode = PreferenceCollector::Options::Mode::kTerminal;
  options.in = &in;
  options.out = out;
  PreferenceCollector collector(transport, options);
  std::vector<preference_t> heard;
  std::mutex mutex;
  transport.Subscribe<preference_t>(channels::kPreference,
                                    [&](const preference_t& p, const RawView&) {
                                      std::lock_guard<std::mutex> lock(mutex);
                                      heard.push_back(p);
                                    });
  transport.Start();
  HeaderStamper designer("designer");
  transport.Publish(channels::kSessionStart, Start(designer));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  transport.Publish(channels::kQuery, Query(designer));
  for (int i = 0; i < 200; ++i) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!heard.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // nothing more follows
  transport.Stop();
  *answered = collector.answered();
  std::lock_guard<std::mutex> lock(mutex);
  return heard;
}

TEST(PreferenceCollectorTest, TerminalShowsFeaturesAndPublishesTheTypedAnswer) {
  std::ostringstream out;
  int64_t answered = 0;
  const std::vector<preference_t> heard = AskAtTerminal("maybe\n  b \n", &out, &answered);
  ASSERT_EQ(answered, 1);
  ASSERT_EQ(heard.size(), 1u);
  EXPECT_EQ(heard[0].answer, preference_t::PREFER_B);
  EXPECT_EQ(heard[0].source, "terminal");
  EXPECT_EQ(heard[0].header.round, 1);
  EXPECT_EQ(heard[0].header.session_id, "terminal-session");
  const std::string shown = out.str();
  EXPECT_NE(shown.find("grass"), std::string::npos) << shown;
  EXPECT_NE(shown.find("0.250"), std::string::npos) << shown;
  EXPECT_NE(shown.find("1.500"), std::string::npos) << shown;
  // The participant is told where they are and the units, never the method.
  EXPECT_NE(shown.find("Round 1 of 1"), std::string::npos) << shown;
  EXPECT_NE(shown.find("length (km)"), std::string::npos) << shown;
  EXPECT_EQ(shown.find("CRED"), std::string::npos) << shown;
  // "maybe" was refused and the question asked again.
  const std::string prompt = "Answer A or B";
  const size_t first = shown.find(prompt);
  ASSERT_NE(first, std::string::npos) << shown;
  EXPECT_NE(shown.find(prompt, first + 1), std::string::npos) << shown;
}

// End of input is a person leaving: the designer is told at once
// (WITHDRAWN, with the reason) instead of waiting for its deadline.
TEST(PreferenceCollectorTest, EndOfInputWithdrawsTheAnswer) {
  std::ostringstream out;
  int64_t answered = 0;
  const std::vector<preference_t> heard = AskAtTerminal("", &out, &answered);
  ASSERT_EQ(heard.size(), 1u);
  EXPECT_EQ(heard[0].answer, preference_t::WITHDRAWN);
  EXPECT_EQ(heard[0].reason, "end of input at the terminal");
  EXPECT_EQ(heard[0].header.round, 1);
  EXPECT_EQ(answered, 0);
}

}  // namespace
}  // namespace cred
