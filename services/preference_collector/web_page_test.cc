#include "services/preference_collector/web_page.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <thread>

namespace cred {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;

WebQuery Query(int round) {
  WebQuery q;
  q.round = round;
  q.num_rounds = 6;
  q.svg_a = "<svg id='a'/>";
  q.svg_b = "<svg id='b'/>";
  q.features = {{"length", "km", 1.5, 2.5}};
  return q;
}

json State(WebPage& page) { return json::parse(page.Handle("GET", "/api/state", "").body); }

HttpReply Answer(WebPage& page, int round, const std::string& choice, double ms = 100) {
  return page.Handle("POST", "/api/answer",
                     json{{"round", round}, {"choice", choice}, {"response_ms", ms}}.dump());
}

TEST(WebPageTest, ShowsTheOpenRoundAndTakesItsAnswerOnce) {
  WebPage page;
  EXPECT_EQ(State(page)["phase"], "waiting");
  page.Show(Query(2));
  const json s = State(page);
  EXPECT_EQ(s["phase"], "query");
  EXPECT_EQ(s["round"], 2);
  EXPECT_EQ(s["num_rounds"], 6);
  EXPECT_EQ(s["features"][0]["unit"], "km");
  EXPECT_EQ(page.Handle("GET", "/api/query/2/a.svg", "").body, "<svg id='a'/>");
  EXPECT_EQ(page.Handle("GET", "/api/query/2/b.svg?x=1", "").body, "<svg id='b'/>");
  EXPECT_EQ(page.Handle("GET", "/api/query/1/a.svg", "").status, 404);

  EXPECT_EQ(Answer(page, 2, "B", 1234.5).status, 200);
  // The same answer again (double click, reload, second tab): acknowledged.
  const HttpReply again = Answer(page, 2, "B");
  EXPECT_EQ(again.status, 200);
  EXPECT_EQ(json::parse(again.body)["repeat"], true);
  // Another answer to the answered round, or to another round: refused.
  const HttpReply changed = Answer(page, 2, "A");
  EXPECT_EQ(changed.status, 409);
  EXPECT_THAT(changed.body, HasSubstr("already answered B"));
  const HttpReply stale = Answer(page, 1, "A");
  EXPECT_EQ(stale.status, 409);
  EXPECT_THAT(stale.body, HasSubstr("round 1 is not open"));
  EXPECT_EQ(page.refused(), 2);

  const auto answer = page.WaitForAnswer(2, std::chrono::milliseconds(0));
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->choice, -1);
  EXPECT_DOUBLE_EQ(answer->response_ms, 1234.5);
  EXPECT_EQ(State(page)["phase"], "waiting");

  // The next round opens before another tab's answer to round 2 arrives: the
  // same answer is acknowledged, another is told round 2's answer, an older
  // round is not open.
  page.Show(Query(3));
  const HttpReply late_same = Answer(page, 2, "B");
  EXPECT_EQ(late_same.status, 200);
  EXPECT_EQ(json::parse(late_same.body)["repeat"], true);
  const HttpReply late_other = Answer(page, 2, "A");
  EXPECT_EQ(late_other.status, 409);
  EXPECT_THAT(late_other.body, HasSubstr("round 2 was already answered B (the open round is 3)"));
  EXPECT_THAT(Answer(page, 1, "B").body, HasSubstr("round 1 is not open"));
  EXPECT_FALSE(page.WaitForAnswer(3, std::chrono::milliseconds(0)).has_value());
  EXPECT_EQ(State(page)["round"], 3);
}

TEST(WebPageTest, RenderedPicturesFollowTheDrawings) {
  WebPage page;
  WebQuery q = Query(3);
  q.pictures = WebQuery::Pictures::kPending;
  page.Show(q);
  EXPECT_EQ(State(page)["pictures"], "pending");
  const HttpReply pending = page.Handle("GET", "/api/query/3/a.png", "");
  EXPECT_EQ(pending.status, 404);
  EXPECT_THAT(pending.body, HasSubstr("being rendered"));
  page.SetPictures(2, "old", "old");  // another round's: ignored
  EXPECT_EQ(State(page)["pictures"], "pending");
  page.SetPictures(3, "PNG-A", "PNG-B");
  EXPECT_EQ(State(page)["pictures"], "ready");
  const HttpReply b = page.Handle("GET", "/api/query/3/b.png", "");
  EXPECT_EQ(b.status, 200);
  EXPECT_EQ(b.content_type, "image/png");
  EXPECT_EQ(b.body, "PNG-B");
  // A domain without pictures: none, and the page does not ask.
  page.Show(Query(4));
  EXPECT_EQ(State(page)["pictures"], "none");
  EXPECT_EQ(page.Handle("GET", "/api/query/4/a.png", "").status, 404);
}

TEST(WebPageTest, MalformedRequestsGetClearErrors) {
  WebPage page;
  page.Show(Query(1));
  for (const std::string body : {"", "{", "[]", "{\"round\": 1}", "{\"round\": \"1\", \"choice\": \"A\"}",
                                 "{\"round\": 1, \"choice\": \"C\"}",
                                 "{\"round\": 1, \"choice\": \"A\", \"response_ms\": -5}",
                                 "{\"round\": 1, \"choice\": \"A\", \"response_ms\": \"fast\"}"}) {
    const HttpReply r = page.Handle("POST", "/api/answer", body);
    EXPECT_EQ(r.status, 400) << body;
    EXPECT_TRUE(json::parse(r.body).contains("error")) << body;
  }
  EXPECT_EQ(page.Handle("GET", "/api/answer", "").status, 405);
  EXPECT_EQ(page.Handle("POST", "/api/state", "").status, 405);
  EXPECT_EQ(page.Handle("GET", "/nothing", "").status, 404);
  EXPECT_EQ(page.Handle("GET", "/api/query/99999999/a.svg", "").status, 404);
  EXPECT_EQ(page.Handle("GET", "/api/query/1/c.svg", "").status, 404);
  // A path that is not UTF-8 is echoed in valid JSON (found by web_request_fuzzer).
  const HttpReply odd = page.Handle("GET", "/api/ans\xf7" "er", "");
  EXPECT_EQ(odd.status, 404);
  EXPECT_FALSE(json::parse(odd.body, nullptr, false).is_discarded());
  EXPECT_FALSE(page.WaitForAnswer(1, std::chrono::milliseconds(0)).has_value());
  // The page itself never names a method.
  const HttpReply html = page.Handle("GET", "/", "");
  EXPECT_THAT(html.content_type, HasSubstr("text/html"));
  EXPECT_THAT(html.body, ::testing::Not(HasSubstr("CRED")));
}

TEST(WebPageTest, AWaiterWakesOnTheAnswerOrOnClose) {
  WebPage page;
  page.Show(Query(1));
  std::thread answerer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    Answer(page, 1, "A");
  });
  const auto answer = page.WaitForAnswer(1, std::chrono::seconds(10));
  answerer.join();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->choice, 1);

  page.Show(Query(2));
  std::thread closer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    page.Close();
  });
  EXPECT_FALSE(page.WaitForAnswer(2, std::chrono::seconds(10)).has_value());
  closer.join();
}

TEST(WebPageTest, TheEndIsShownAndRefusesAnswers) {
  WebPage page;
  page.Show(Query(6));
  page.ShowEnd("The session is complete. Thank you!");
  EXPECT_FALSE(page.WaitUntilEndSeen(std::chrono::milliseconds(0)));
  const json s = State(page);
  EXPECT_EQ(s["phase"], "ended");
  EXPECT_EQ(s["message"], "The session is complete. Thank you!");
  EXPECT_TRUE(page.WaitUntilEndSeen(std::chrono::milliseconds(0)));
  const HttpReply late = Answer(page, 6, "A");
  EXPECT_EQ(late.status, 409);
  EXPECT_EQ(json::parse(late.body)["closed"], true);
  // A new session starts from a clean page.
  page.NewSession();
  EXPECT_EQ(State(page)["phase"], "waiting");
  EXPECT_EQ(State(page)["round"], 0);
}

WebStep Questionnaire(int id) {
  WebStep step;
  step.id = id;
  step.kind = "questionnaire";
  step.title = "About the part you just finished";
  step.items = {{"tlx", "effort", "Effort", 7, "very low", "very high"},
                {"ease", "rating", "It was easy", 5, "no", "yes"}};
  return step;
}

HttpReply Step(WebPage& page, const json& body) {
  return page.Handle("POST", "/api/step", body.dump());
}

json Rated(int id, int effort, int ease) {
  return {{"id", id},
          {"values", {{{"questionnaire", "tlx"}, {"item", "effort"}, {"value", effort}},
                      {{"questionnaire", "ease"}, {"item", "rating"}, {"value", ease}}}}};
}

TEST(WebPageTest, AStudyStepIsShownAndTakesOneCompleteValidAnswer) {
  WebPage page;
  page.ShowStep(Questionnaire(4));
  const json s = State(page);
  EXPECT_EQ(s["phase"], "step");
  EXPECT_EQ(s["step"]["id"], 4);
  EXPECT_EQ(s["step"]["items"][1]["points"], 5);
  // Incomplete, out of range, for another item or another step: refused.
  EXPECT_EQ(Step(page, {{"id", 4}, {"values", json::array()}}).status, 400);
  EXPECT_THAT(Step(page, Rated(4, 8, 3)).body, HasSubstr("rated 1..7"));
  EXPECT_EQ(Step(page, Rated(4, 0, 3)).status, 400);
  json wrong_item = Rated(4, 2, 3);
  wrong_item["values"][0]["item"] = "frustration";
  EXPECT_EQ(Step(page, wrong_item).status, 400);
  EXPECT_EQ(Step(page, Rated(3, 2, 3)).status, 409);
  EXPECT_EQ(page.Handle("POST", "/api/step", "{not json").status, 400);
  EXPECT_FALSE(page.WaitForStep(4, std::chrono::milliseconds(0)).has_value());
  // The answer is taken once; the same again is acknowledged, another refused.
  EXPECT_EQ(Step(page, Rated(4, 2, 3)).status, 200);
  EXPECT_EQ(json::parse(Step(page, Rated(4, 2, 3)).body)["repeat"], true);
  EXPECT_EQ(Step(page, Rated(4, 2, 4)).status, 409);
  EXPECT_EQ(State(page)["phase"], "waiting");
  const auto answer = page.WaitForStep(4, std::chrono::milliseconds(0));
  ASSERT_TRUE(answer.has_value());
  ASSERT_EQ(answer->values.size(), 2u);
  EXPECT_EQ(answer->values[0].value, 2);
  EXPECT_EQ(answer->values[1].item, "rating");
  EXPECT_EQ(answer->values[1].value, 3);
}

TEST(WebPageTest, AParticipantIdIsCheckedAndAnEarlierSessionsAnswerRefused) {
  WebPage page;
  WebStep consent;
  consent.id = 1;
  consent.kind = "consent";
  consent.ask_participant_id = true;
  page.ShowStep(consent);
  EXPECT_EQ(Step(page, {{"id", 1}, {"participant_id", "a b<script>"}}).status, 400);
  EXPECT_EQ(Step(page, {{"id", 1}, {"participant_id", std::string(65, 'x')}}).status, 400);
  EXPECT_EQ(Step(page, {{"id", 1}, {"participant_id", "P-07_b.2"}}).status, 200);
  EXPECT_EQ(page.WaitForStep(1, std::chrono::milliseconds(0))->participant_id, "P-07_b.2");

  // Round 1 of one session, then round 1 of the next: an answer sent for
  // the first (a late retry) is not taken for the second.
  page.NewSession();
  const int first = State(page)["session"];
  page.Show(Query(1));
  EXPECT_EQ(page.Handle("POST", "/api/answer",
                        json{{"round", 1}, {"choice", "A"}, {"session", first}}.dump())
                .status,
            200);
  page.NewSession();
  page.Show(Query(1));
  const HttpReply late = page.Handle(
      "POST", "/api/answer", json{{"round", 1}, {"choice", "A"}, {"session", first}}.dump());
  EXPECT_EQ(late.status, 409);
  EXPECT_THAT(late.body, HasSubstr("earlier session"));
  EXPECT_FALSE(page.WaitForAnswer(1, std::chrono::milliseconds(0)).has_value());
}

}  // namespace
}  // namespace cred
