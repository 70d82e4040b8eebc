#include "services/preference_collector/preference_collector.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <iomanip>
#include <iostream>
#include <limits>
#include <thread>

#include "common/session_config.h"
#include "domains/registry.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

namespace cred {

void AddWebCollectorFlags(CLI::App& app, WebServer::Options* web, WebPage::Options* page) {
  app.add_option("--web-port", web->port,
                 "--user web: the port of the participant's page (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  app.add_option("--web-listen", web->listen,
                 "--user web: the address the page listens on; the default serves this host "
                 "only, 0.0.0.0 opens it to every network this host is on")
      ->capture_default_str();
  app.add_flag_function(
      "--hide-features", [page](int64_t) { page->show_features = false; },
      "--user web: do not offer the feature values on the page");
}

PreferenceCollector::PreferenceCollector(Transport& transport, Options options)
    : transport_(transport),
      options_(std::move(options)),
      stamper_(options_.sender),
      subscriptions_(transport) {
  CRED_CHECK_ARG(options_.think_ms >= 0, "think_ms = " << options_.think_ms << " must be >= 0");
  if (!options_.in) options_.in = &std::cin;
  if (!options_.out) options_.out = &std::cout;
  if (options_.mode == Options::Mode::kWeb) {
    if (options_.shared_page != nullptr) {
      page_ = options_.shared_page;
    } else {
      owned_page_ = std::make_unique<WebPage>(options_.page);
      page_ = owned_page_.get();
      server_ = std::make_unique<WebServer>(*page_, options_.web);
    }
  }
  queue_ = std::make_unique<WorkQueue>(options_.sender);
  subscriptions_.Add<session_start_t>(channels::kSessionStart,
                                      [this](const session_start_t& m) { OnSessionStart(m); });
  subscriptions_.Add<query_t>(channels::kQuery, [this](const query_t& m) { OnQuery(m); });
  subscriptions_.Add<session_end_t>(channels::kSessionEnd,
                                    [this](const session_end_t& m) { OnSessionEnd(m); });
  const auto beat = Heartbeater::Options::Service(kPreferenceCollectorRole, options_.sender,
                                                   options_.heartbeat_period_ms);
  heartbeat_ = std::make_unique<Heartbeater>(transport_, beat, [this](heartbeat_t& b) {
    std::lock_guard<std::mutex> lock(mutex_);
    b.header.session_id = session_id_;
    b.requests_handled = answered_;
  });
}

PreferenceCollector::~PreferenceCollector() {
  heartbeat_.reset();
  subscriptions_.Clear();
  stopping_ = true;
  if (owned_page_) {
    // A participant's page polls every 200 ms: let it show the end before
    // the server goes away.
    page_->WaitUntilEndSeen(std::chrono::seconds(3));
    page_->Close();  // a round waiting for its answer returns
  }
  queue_.reset();
  if (pictures_.valid()) pictures_.wait();
  server_.reset();
}

std::string PreferenceCollector::web_url() const { return server_ ? server_->url() : ""; }

int64_t PreferenceCollector::answered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return answered_;
}

int64_t PreferenceCollector::rejected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rejected_;
}

void PreferenceCollector::OnSessionStart(const session_start_t& start) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (start.header.session_id == session_id_) {  // a re-announcement
    if (CheckSender(start.header, channels::kSessionStart).empty()) binding_.Announced();
    return;
  }
  if (!options_.session_filter.empty() && start.header.session_id != options_.session_filter) {
    return;
  }
  if (!binding_.Free()) {
    ++rejected_;  // bound to the session it answers until that one ends
    spdlog::debug("{}: ignoring SESSION_START of '{}' while answering '{}'", options_.sender,
                  start.header.session_id, session_id_);
    return;
  }
  std::string bad = CheckSender(start.header, channels::kSessionStart);
  if (bad.empty()) bad = MessageValidator().Check(start);
  if (!bad.empty()) {
    ++rejected_;
    spdlog::warn("{}: rejected {}: {}", options_.sender, channels::kSessionStart, bad);
    return;
  }
  if (options_.mode == Options::Mode::kSimulated) {
    try {
      CRED_CHECK_ARG(start.has_true_w, "a simulated user needs the session's ground-truth w");
      const SessionConfig config = SessionConfig::FromJson(nlohmann::json::parse(start.config_json));
      SimulatedUser::Options user;
      user.w = ToEigen(start.true_w);
      if (config.user.beta > 0) {
        user.rationality = SimulatedUser::Rationality::kBoltzmann;
        user.beta = config.user.beta;
      }
      user.seed = config.user.seed;
      user_ = std::make_unique<SimulatedUser>(user);
    } catch (const std::exception& e) {
      ++rejected_;
      spdlog::warn("{}: rejected session '{}': {}", options_.sender, start.header.session_id,
                   e.what());
      return;
    }
  }
  session_id_ = start.header.session_id;
  binding_.Bind(session_id_);
  feature_names_ = start.feature_names;
  feature_units_ = start.feature_units;
  num_rounds_ = start.num_rounds;
  config_json_ = start.config_json;
  if (page_) page_->NewSession();
  validator_.set_session_id(session_id_);
  validator_.set_feature_dim(start.num_features);
  validator_.set_theta_dim(start.theta_dim);
  last_round_answered_ = 0;
  last_answer_.reset();
}

void PreferenceCollector::OnSessionEnd(const session_end_t& end) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (end.header.session_id == session_id_ && CheckSender(end.header, channels::kSessionEnd).empty() &&
      validator_.Check(end).empty()) {
    binding_.End();
    if (page_ && !owned_page_) {
      page_->ShowWaiting();  // the page's owner shows what comes next
    } else if (page_) {
      page_->ShowEnd(end.why == session_end_t::WHY_COMPLETED
                         ? "The session is complete. Thank you!"
                         : "The session has ended" + (end.detail.empty() ? std::string(".")
                                                                         : ": " + end.detail));
    }
  }
}

void PreferenceCollector::OnQuery(const query_t& query) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (session_id_.empty()) {
    // Joining late (or restarted): the next SESSION_START announces the session.
    spdlog::debug("{}: QUERY of session '{}' before its SESSION_START", options_.sender,
                  query.header.session_id);
    return;
  }
  if (const std::string bad = CheckSender(query.header, channels::kQuery); !bad.empty()) {
    ++rejected_;
    spdlog::warn("{}: rejected {} (round {}): {}", options_.sender, channels::kQuery,
                 query.header.round, bad);
    return;
  }
  if (query.header.session_id == session_id_ && query.header.round <= last_round_answered_ &&
      query.header.round >= 1) {
    // A re-sent query: our answer may have been lost. Repeat it; a round
    // still being answered is ignored (the person is asked once).
    if (query.header.round == last_round_answered_ && last_answer_) {
      preference_t again = *last_answer_;
      again.header = stamper_.Make(session_id_, again.header.round);
      transport_.Publish(channels::kPreference, again);
    }
    return;
  }
  // Any later round: a restarted collector joins at the round that is open.
  std::string bad = CheckHeader(query.header, session_id_, last_round_answered_ + 1,
                                std::numeric_limits<int>::max());
  if (bad.empty()) bad = validator_.Check(query);
  if (bad.empty()) {
    try {
      FromMessage(query, static_cast<int>(feature_names_.size()));
    } catch (const std::exception& e) {
      bad = e.what();
    }
  }
  if (!bad.empty()) {
    ++rejected_;
    spdlog::warn("{}: rejected {} from '{}' (round {}): {}", options_.sender, channels::kQuery,
                 query.header.sender, query.header.round, bad);
    return;
  }
  last_round_answered_ = query.header.round;
  last_answer_.reset();
  queue_->Post([this, query] { Answer(query); });
}

std::optional<Answer> PreferenceCollector::AskPerson(const query_t& query) {
  std::ostream& out = *options_.out;
  int num_rounds = 0;
  std::vector<std::string> units;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    num_rounds = num_rounds_;
    units = feature_units_;
  }
  // The method is not shown: the participant is blinded to it.
  out << "\nRound " << query.header.round << " of " << num_rounds << ": which do you prefer?\n";
  out << std::left << std::setw(22) << "feature" << std::right << std::setw(12) << "A"
      << std::setw(12) << "B" << "\n";
  for (size_t i = 0; i < feature_names_.size(); ++i) {
    const std::string unit = i < units.size() && !units[i].empty() ? " (" + units[i] + ")" : "";
    out << std::left << std::setw(22) << feature_names_[i] + unit << std::right << std::fixed
        << std::setprecision(3) << std::setw(12) << query.a.features[i] << std::setw(12)
        << query.b.features[i] << "\n";
  }
  for (;;) {
    out << "Answer A or B: " << std::flush;
    std::string line;
    if (!std::getline(*options_.in, line)) return std::nullopt;
    try {
      return ParseAnswer(line);
    } catch (const std::exception& e) {
      out << e.what() << "\n";
    }
  }
}

void PreferenceCollector::Answer(const query_t& query) {
  const auto start = std::chrono::steady_clock::now();
  std::optional<cred::Answer> answer;
  std::string source;
  std::optional<double> browser_ms;  // the page measures its own response time
  if (options_.mode == Options::Mode::kSimulated) {
    // Thinking, in slices so a stopping collector does not wait it out.
    const auto until = start + std::chrono::milliseconds(options_.think_ms);
    while (std::chrono::steady_clock::now() < until && !stopping_) {
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
          until - std::chrono::steady_clock::now(), std::chrono::milliseconds(20)));
    }
    std::lock_guard<std::mutex> lock(mutex_);  // OnSessionStart may replace the user
    if (!user_ || query.header.session_id != session_id_) return;
    answer = user_->Choose(query.header.round, ToEigen(query.a.features),
                           ToEigen(query.b.features));
    source = "simulated";
  } else if (options_.mode == Options::Mode::kWeb) {
    const std::optional<WebAnswer> on_page = AskOnPage(query);
    if (!on_page) {
      if (stopping_) Withdraw(query, "web", "the web collector was closed");
      return;  // else the session ended: nothing to answer
    }
    answer = on_page->choice > 0 ? cred::Answer::kA : cred::Answer::kB;
    source = "web";
    browser_ms = on_page->response_ms;
  } else {
    answer = AskPerson(query);
    source = "terminal";
    if (!answer) {
      spdlog::warn("{}: end of input; round {} will not be answered", options_.sender,
                   query.header.round);
      Withdraw(query, "terminal", "end of input at the terminal");
      return;
    }
  }
  preference_t p;
  p.header = stamper_.Make(query.header.session_id, query.header.round);
  p.answer = static_cast<int8_t>(AnswerSign(*answer));
  p.source = source;
  p.response_ms = browser_ms ? *browser_ms
                             : std::chrono::duration<double, std::milli>(
                                   std::chrono::steady_clock::now() - start)
                                   .count();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (query.header.session_id != session_id_) return;
    if (query.header.round == last_round_answered_) last_answer_ = p;
    ++answered_;
  }
  transport_.Publish(channels::kPreference, p);
}

void PreferenceCollector::Withdraw(const query_t& query, const std::string& source,
                                   const std::string& reason) {
  preference_t p{};
  p.header = stamper_.Make(query.header.session_id, query.header.round);
  p.answer = preference_t::WITHDRAWN;
  p.source = source;
  p.reason = reason;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (query.header.session_id != session_id_) return;
    if (query.header.round == last_round_answered_) last_answer_ = p;  // re-sent on re-sends
  }
  transport_.Publish(channels::kPreference, p);
}

std::optional<WebAnswer> PreferenceCollector::AskOnPage(const query_t& query) {
  std::string config;
  WebQuery q;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (query.header.session_id != session_id_) return std::nullopt;
    config = config_json_;
    q.num_rounds = num_rounds_;
  }
  q.round = query.header.round;
  if (pictures_.valid()) pictures_.wait();  // the last round's renderer is done with domain_
  std::shared_ptr<const Environment> env;
  Trajectory a, b;
  try {
    if (!domain_ || config != drawn_config_) {
      domain_.reset();
      domain_ = MakeDomain(SessionConfig::FromJson(nlohmann::json::parse(config)).domain);
      drawn_config_ = config;
    }
    env = domain_->MakeEnvironment(ToEigen(query.theta));
    a = FromMessage(query.a);
    b = FromMessage(query.b);
    q.svg_a = domain_->DrawSvg(*env, {&a});
    q.svg_b = domain_->DrawSvg(*env, {nullptr, &b});
    std::lock_guard<std::mutex> lock(mutex_);
    for (size_t i = 0; i < feature_names_.size(); ++i) {
      q.features.push_back({feature_names_[i], feature_units_[i], query.a.features[i],
                            query.b.features[i]});
    }
  } catch (const std::exception& e) {
    // The person still answers; the page says why there is no picture.
    spdlog::warn("{}: cannot draw round {}: {}", options_.sender, q.round, e.what());
    const std::string svg = "<svg xmlns='http://www.w3.org/2000/svg' width='400' height='60'>"
                            "<text x='10' y='30'>No picture: the domain could not be drawn."
                            "</text></svg>";
    q.svg_a = q.svg_b = svg;
  }
  const int round = q.round;
  q.pictures = env ? WebQuery::Pictures::kPending : WebQuery::Pictures::kNone;
  page_->Show(std::move(q));
  if (env) {
    // The rendered pictures (tabletop: MuJoCo) come second, on a thread of
    // their own: the drawings are on the page meanwhile, and an answer given
    // before they are ready is published at once.
    pictures_ = std::async(std::launch::async, [this, env, a, b, round] {
      std::string png_a, png_b;
      try {
        png_a = domain_->DrawPicturePng(*env, {&a});
        if (!png_a.empty()) png_b = domain_->DrawPicturePng(*env, {nullptr, &b});
      } catch (const std::exception& e) {
        spdlog::warn("{}: cannot render round {}: {}", options_.sender, round, e.what());
      }
      page_->SetPictures(round, std::move(png_a), std::move(png_b));
    });
  }
  while (!stopping_) {
    if (auto answer = page_->WaitForAnswer(query.header.round, std::chrono::milliseconds(200))) {
      return answer;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (query.header.session_id != session_id_ || binding_.ended()) return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace cred
