#pragma once
// The participant's page of the web collector (docs/web-collector.md): what
// it shows (the open query drawn by the domain, "round k of N", a waiting
// indicator, the end) and the answers it takes. The HTTP server
// (web_server.h) hands every request to Handle(), so the request handling is
// tested and fuzzed without sockets.
//
//   GET  /                     the page (HTML with its script)
//   GET  /api/state            JSON: phase, round, num_rounds, waited_ms, features, message
//   GET  /api/query/K/a.svg    the drawing of option A (B: b.svg) of round K, while open
//   GET  /api/query/K/a.png    its rendered picture, where the domain has one (state: pictures)
//   POST /api/answer           {"round": K, "choice": "A"|"B", "response_ms": T, "session": S}
//   POST /api/step             {"id": N, "participant_id": "...", "values": [{"questionnaire":
//                              Q, "item": I, "value": V}, ...]}: the answer to a study step
//
// Answers are idempotent: the first answer to the open round is taken; the
// same answer again (a double click, a reload, a second tab) is acknowledged
// and changes nothing; a different answer to an answered round, or an answer
// to a round that is not open, is refused (409) with a message for the page.
// The participant never sees the method's name: the page has none to show.
//
// A user study (docs/study.md) shows its own steps on the same page between
// sessions: consent, a task's instructions, questionnaires, the end. Each
// session gets a new number (NewSession; "session" in the state), so an
// answer meant for round K of the last session is never taken for round K
// of the next.

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace cred {

struct WebQuery {
  int round = 0;
  int num_rounds = 0;
  std::string svg_a, svg_b;  // the domain's drawings of options A and B
  // Rendered pictures (PNG), which come later (SetPictures): they take a
  // renderer, and the drawings are enough to answer.
  enum class Pictures { kPending, kReady, kNone };
  Pictures pictures = Pictures::kNone;
  std::string png_a, png_b;
  struct Feature {
    std::string name, unit;
    double a = 0, b = 0;
  };
  std::vector<Feature> features;  // shown only when the page shows features
};

struct WebAnswer {
  int round = 0;
  int choice = 0;            // +1: A, -1: B
  double response_ms = 0;    // measured in the browser, from the picture to the click
};

// A study step the page shows instead of a query, until it is answered.
struct WebStep {
  int id = 0;            // distinct for every step shown; its answer names it
  std::string kind;      // "consent", "instructions", "questionnaire": how the page lays it out
  std::string title;
  std::string text;      // paragraphs separated by blank lines
  std::string error;     // shown above the step (e.g. why the last answer was refused)
  std::string button = "Continue";
  bool ask_participant_id = false;  // a field for the participant's id (may be left empty)
  struct Item {
    std::string questionnaire, item;  // as stored: e.g. "tlx", "mental demand"
    std::string label;                // what the participant reads
    int points = 7;                   // rated 1..points
    std::string low_label, high_label;
  };
  std::vector<Item> items;  // every item must be rated
};

struct WebStepAnswer {
  int id = 0;
  std::string participant_id;  // "" when not asked or left empty
  struct Value {
    std::string questionnaire, item;
    int value = 0;
  };
  std::vector<Value> values;  // one per item of the step, in its order
};

struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

class WebPage {
 public:
  struct Options {
    bool show_features = true;  // a study may hide the feature values
    std::string title = "Which do you prefer?";
  };

  WebPage() : WebPage(Options()) {}
  explicit WebPage(Options options);

  // A new session: forgets the last one's rounds and end.
  void NewSession();
  // Shows a study step until it is answered (WaitForStep).
  void ShowStep(WebStep step);
  // Waits up to timeout for the answer to step `id`; nullopt on timeout or
  // after Close().
  std::optional<WebStepAnswer> WaitForStep(int id, std::chrono::milliseconds timeout);
  // Opens a round: the page shows q until it is answered.
  void Show(WebQuery q);
  // The rendered pictures of round `round` (both "": the domain has none).
  void SetPictures(int round, std::string png_a, std::string png_b);
  // Between rounds: the page shows that the next question is being prepared.
  void ShowWaiting();
  // The session is over; message is shown on the end page.
  void ShowEnd(const std::string& message);

  // Waits up to timeout for the answer to `round`; nullopt on timeout or
  // after Close().
  std::optional<WebAnswer> WaitForAnswer(int round, std::chrono::milliseconds timeout);
  // After ShowEnd: waits up to timeout until a page has fetched the end (so
  // a participant sees it before the server goes away). True when one did.
  bool WaitUntilEndSeen(std::chrono::milliseconds timeout);
  // Wakes every waiter; later waits return at once.
  void Close();

  // Handles one request. Never throws: malformed requests get a 4xx reply.
  HttpReply Handle(const std::string& method, const std::string& path,
                   const std::string& body);

  // Refused answers so far (stale rounds, changed answers, malformed bodies).
  int64_t refused() const;

 private:
  enum class Phase { kWaiting, kQuery, kStep, kEnded };
  HttpReply State() const;
  HttpReply Drawing(int round, char option, bool png) const;
  HttpReply TakeAnswer(const std::string& body);
  HttpReply TakeStep(const std::string& body);

  Options options_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  Phase phase_ = Phase::kWaiting;
  std::optional<WebQuery> query_;           // the open (or last) round
  std::optional<WebAnswer> answer_;         // the answer to query_, once given
  // The answer to the round before query_: a second tab's or a retried
  // answer to it can arrive after the next round has opened.
  std::optional<WebAnswer> previous_answer_;
  int session_ = 0;                         // NewSession's count
  std::optional<WebStep> step_;             // the open (or last) study step
  std::optional<WebStepAnswer> step_answer_;  // the answer to step_, once given
  std::chrono::steady_clock::time_point waiting_since_ = std::chrono::steady_clock::now();
  std::string end_message_;
  bool closed_ = false;
  mutable bool end_seen_ = false;  // a page fetched the state after ShowEnd
  int64_t refused_ = 0;
};

}  // namespace cred
