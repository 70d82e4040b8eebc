#pragma once
// Preference collector: shows each QUERY to whoever answers and publishes the
// PREFERENCE. Answerers: a simulated user that answers with the session's
// ground-truth w (SESSION_START's true_w; noiseless or Boltzmann-rational as
// the session config's user says), a person at a terminal who sees both
// options' features and types A or B, or a person at a web page
// (web_page.h) that shows both options drawn by the session's domain.
//
// Idempotent (docs/protocol.md): the designer re-sends the QUERY of the open
// round until it hears the answer. A query already answered gets the same
// PREFERENCE again (the answer may have been lost); one being answered is
// ignored, so a person is asked once. Simulated answers depend only on the
// user's seed and the round, so a restarted collector answers alike.

#include <CLI/CLI.hpp>

#include <atomic>
#include <future>
#include <cstdio>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>
#include <string>

#include "common/domain.h"
#include "common/likelihood.h"
#include "common/users.h"
#include "services/preference_collector/web_page.h"
#include "services/preference_collector/web_server.h"
#include "services/wire/heartbeat.h"
#include "services/wire/session_binding.h"
#include "services/wire/message_validator.h"
#include "services/wire/messages.h"
#include "services/wire/subscriptions.h"
#include "services/wire/transport.h"
#include "services/wire/work_queue.h"

namespace cred {

// --web-port, --web-listen and --hide-features, for cred run and
// cred-preference-collector.
void AddWebCollectorFlags(CLI::App& app, WebServer::Options* web, WebPage::Options* page);

class PreferenceCollector {
 public:
  struct Options {
    std::string sender = kCollectorSender;
    enum class Mode { kSimulated, kTerminal, kWeb };
    Mode mode = Mode::kSimulated;
    // Web mode: where the page is served, and what it shows.
    WebServer::Options web;
    WebPage::Options page;
    // Web mode: a page served by someone else (a user study shows its own
    // steps on it between sessions). The collector then starts no server,
    // shows no end page (the owner shows what comes next) and never closes
    // the page; it must outlive the collector.
    WebPage* shared_page = nullptr;
    std::istream* in = nullptr;   // terminal input (default std::cin)
    std::ostream* out = nullptr;  // terminal output (default std::cout)
    // Only this session is answered; empty: the first SESSION_START heard,
    // until that session ends or falls silent (session_binding.h).
    std::string session_filter;
    int heartbeat_period_ms = 500;
    // Simulated mode: how long the simulated user "thinks" before each
    // answer, as a person would (for measuring what the designer does
    // meanwhile, e.g. Designer::Options::speculate).
    int think_ms = 0;
  };

  PreferenceCollector(Transport& transport, Options options);
  ~PreferenceCollector();
  PreferenceCollector(const PreferenceCollector&) = delete;
  PreferenceCollector& operator=(const PreferenceCollector&) = delete;

  int64_t answered() const;
  int64_t rejected() const;
  // Web mode: the page's address (e.g. http://127.0.0.1:8080/); else "".
  std::string web_url() const;

 private:
  void OnSessionStart(const session_start_t& start);
  void OnQuery(const query_t& query);
  void OnSessionEnd(const session_end_t& end);
  void Answer(const query_t& query);
  // Asks at the terminal until it reads A or B; nullopt at end of input.
  std::optional<cred::Answer> AskPerson(const query_t& query);
  // Shows the query on the web page and waits for its answer; nullopt when
  // the collector stops or the session ends first.
  std::optional<WebAnswer> AskOnPage(const query_t& query);
  // Tells the designer the person will not answer this query.
  void Withdraw(const query_t& query, const std::string& source, const std::string& reason);

  Transport& transport_;
  Options options_;
  HeaderStamper stamper_;
  std::unique_ptr<WorkQueue> queue_;
  mutable std::mutex mutex_;
  std::string session_id_;
  SessionBinding binding_;  // which session is served, until it ends or falls silent
  std::vector<std::string> feature_names_;
  std::vector<std::string> feature_units_;  // as many as feature_names_
  int num_rounds_ = 0;
  std::string config_json_;              // web mode: the session's, to draw its domain
  // Web mode, work queue only: the session's domain, made when first drawn.
  std::unique_ptr<Domain> domain_;
  std::string drawn_config_;  // the config domain_ was made from
  std::future<void> pictures_;  // rendering the open round's pictures, if any
  std::atomic<bool> stopping_{false};
  int last_round_answered_ = 0;          // the latest round asked (answered or being answered)
  std::optional<preference_t> last_answer_;  // the answer to it, once given
  int64_t answered_ = 0;
  int64_t rejected_ = 0;
  std::unique_ptr<SimulatedUser> user_;
  MessageValidator validator_;  // sizes, dimensions, finite values
  std::unique_ptr<WebPage> owned_page_;  // web mode, unless shared_page
  WebPage* page_ = nullptr;              // web mode: owned_page_ or shared_page
  std::unique_ptr<WebServer> server_;    // web mode with an own page; after it: stops first
  Subscriptions subscriptions_;
  std::unique_ptr<Heartbeater> heartbeat_;  // last: stops first
};

}  // namespace cred
