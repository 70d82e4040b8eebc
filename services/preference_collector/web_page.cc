#include "services/preference_collector/web_page.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace cred {
namespace {

// The page: two panels side by side (A left, B right), buttons and keys,
// "round k of N", a waiting indicator with the time so far, the end page.
// It polls /api/state; the response time runs from the moment both pictures
// are on the screen to the click or key.
constexpr const char* kPageHtml = R"html(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>Which do you prefer?</title>
<style>
 body{font-family:sans-serif;margin:0;background:#f4f4f4;color:#222}
 header{display:flex;justify-content:space-between;align-items:baseline;padding:10px 20px;background:#fff;border-bottom:1px solid #ccc}
 h1{font-size:1.3em;margin:0}
 #progress{font-size:1.1em;font-weight:bold}
 main{padding:12px 20px}
 .panels{display:flex;gap:16px}
 figure{flex:1;margin:0;background:#fff;border:2px solid #bbb;border-radius:6px;padding:8px;text-align:center}
 figure h2{margin:4px 0 8px;font-size:1.4em}
 .drawing svg{width:100%;height:auto;max-height:70vh}
 .picture img{width:100%;height:auto;border-radius:4px}
 button{font-size:1.3em;padding:10px 40px;margin:10px;border-radius:6px;border:1px solid #666;background:#e8f0ff;cursor:pointer}
 button:disabled{background:#ddd;color:#888;cursor:default}
 #message{color:#a00;min-height:1.4em;margin:6px 0}
 #waiting,#end{font-size:1.4em;text-align:center;padding:60px}
 #step{max-width:52em;margin:0 auto;background:#fff;border:1px solid #bbb;border-radius:6px;padding:12px 24px;font-size:1.1em}
 #step fieldset{border:1px solid #ccc;border-radius:4px;margin:10px 0}
 #step .scale{display:flex;gap:10px;align-items:center;flex-wrap:wrap}
 #step .scale label{display:flex;flex-direction:column;align-items:center;font-size:.9em}
 #step .step-error{color:#a00}
 table{border-collapse:collapse;margin:8px auto}
 td,th{border:1px solid #bbb;padding:3px 10px;text-align:right}
 .hidden{display:none}
</style></head>
<body>
<header><h1 id="title">Which do you prefer?</h1><span id="progress"></span></header>
<main>
 <div id="message" role="alert"></div>
 <section id="query" class="hidden">
  <div class="panels">
   <figure id="panel-a"><h2>A</h2><div class="drawing" id="drawing-a"></div><div class="picture" id="picture-a"></div>
    <button id="choose-a" disabled>I prefer A</button></figure>
   <figure id="panel-b"><h2>B</h2><div class="drawing" id="drawing-b"></div><div class="picture" id="picture-b"></div>
    <button id="choose-b" disabled>I prefer B</button></figure>
  </div>
  <p style="text-align:center;color:#555">Keys: A or &larr; for A, B or &rarr; for B.</p>
  <details id="feature-details" class="hidden"><summary>Feature values</summary>
   <table id="features"></table></details>
 </section>
 <section id="step" class="hidden"></section>
 <section id="waiting">Preparing the next question&hellip; <span id="waited"></span></section>
 <section id="end" class="hidden"></section>
</main>
<script>
"use strict";
let shown = null;    // {round, t0, answered}
// For measuring (tests/web_latency.cc): when each answer was given and when
// the next round's pictures were on the screen, in performance.now() ms.
window.credTimings = [];
let sending = false;
let loading = null;  // the round whose pictures are being fetched
const $ = (id) => document.getElementById(id);
function show(id) { for (const s of ["query", "step", "waiting", "end"]) $(s).classList.toggle("hidden", s !== id); }
function buttons(on) { $("choose-a").disabled = !on; $("choose-b").disabled = !on; }
let stepShown = null;  // the id of the study step on the page
async function loadRound(s) {
  loading = `${s.session}/${s.round}`;
  const get = async (o) => { const r = await fetch(`/api/query/${s.round}/${o}.svg`, {cache: "no-store"});
                             if (!r.ok) throw new Error(await r.text()); return r.text(); };
  try {
    const [a, b] = await Promise.all([get("a"), get("b")]);
    $("drawing-a").innerHTML = a;
    $("drawing-b").innerHTML = b;
    $("picture-a").innerHTML = "";
    $("picture-b").innerHTML = "";
    const rows = (s.features || []).map(f => `<tr><th>${f.name}${f.unit ? " (" + f.unit + ")" : ""}</th><td>${f.a.toPrecision(4)}</td><td>${f.b.toPrecision(4)}</td></tr>`);
    $("features").innerHTML = "<tr><th></th><th>A</th><th>B</th></tr>" + rows.join("");
    $("feature-details").classList.toggle("hidden", rows.length === 0);
    show("query");
    requestAnimationFrame(() => {
      shown = {round: s.round, session: s.session, t0: performance.now(), answered: false};
      const last = window.credTimings[window.credTimings.length - 1];
      if (last && last.round < s.round && last.next_shown === undefined) last.next_shown = shown.t0;
      $("query").dataset.round = String(s.round);
      $("message").textContent = "";
      buttons(true);
    });
  } catch (e) {
    $("message").textContent = "Could not load the pictures: " + e.message;
  } finally { loading = null; }
}
function el(tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = text;
  if (cls) e.className = cls;
  return e;
}
// A study step: consent, instructions or questionnaire (text only through
// textContent: the plan's words are never parsed as HTML).
function renderStep(st) {
  if (stepShown === st.id) return;
  stepShown = st.id;
  const box = $("step");
  box.innerHTML = "";
  box.dataset.kind = st.kind;
  box.dataset.id = String(st.id);
  box.appendChild(el("h2", st.title));
  if (st.error) box.appendChild(el("p", st.error, "step-error"));
  for (const para of st.text.split(/\n\s*\n/)) if (para.trim()) box.appendChild(el("p", para));
  const form = el("form");
  form.id = "step-form";
  if (st.ask_participant_id) {
    const label = el("label", "Your participant id (leave empty if you were not given one): ");
    const input = el("input");
    input.id = "participant-id";
    input.maxLength = 64;
    label.appendChild(input);
    form.appendChild(label);
  }
  st.items.forEach((it, i) => {
    const fs = el("fieldset", undefined, "item");
    fs.appendChild(el("legend", it.label));
    const scale = el("div", undefined, "scale");
    scale.appendChild(el("span", it.low_label));
    if (it.points <= 11) {
      for (let v = 1; v <= it.points; ++v) {
        const label = el("label");
        const radio = el("input");
        radio.type = "radio"; radio.name = `item-${i}`; radio.value = String(v); radio.id = `item-${i}-${v}`;
        label.appendChild(radio);
        label.appendChild(el("span", String(v)));
        scale.appendChild(label);
      }
    } else {
      const input = el("input");
      input.type = "number"; input.min = "1"; input.max = String(it.points); input.id = `item-${i}`;
      scale.appendChild(input);
    }
    scale.appendChild(el("span", it.high_label));
    fs.appendChild(scale);
    form.appendChild(fs);
  });
  const submit = el("button", st.button);
  submit.type = "submit";
  submit.id = "step-submit";
  form.appendChild(submit);
  form.addEventListener("submit", (e) => { e.preventDefault(); submitStep(st); });
  box.appendChild(form);
  $("message").textContent = "";
  show("step");
}
async function submitStep(st) {
  if (sending) return;
  const values = [];
  let missing = 0;
  st.items.forEach((it, i) => {
    let v = NaN;
    if (it.points <= 11) {
      const checked = document.querySelector(`input[name="item-${i}"]:checked`);
      if (checked) v = Number(checked.value);
    } else {
      v = Number($(`item-${i}`).value);
    }
    if (!Number.isInteger(v) || v < 1 || v > it.points) ++missing;
    else values.push({questionnaire: it.questionnaire, item: it.item, value: v});
  });
  if (missing > 0) {
    $("message").textContent = `Please answer every question (${missing} left).`;
    return;
  }
  const body = {id: st.id, values};
  if (st.ask_participant_id) body.participant_id = $("participant-id").value.trim();
  sending = true;
  $("step-submit").disabled = true;
  try {
    const r = await fetch("/api/step", {method: "POST", headers: {"Content-Type": "application/json"},
      body: JSON.stringify(body)});
    const reply = await r.json();
    if (r.ok) { $("message").textContent = ""; show("waiting"); }
    else { $("message").textContent = reply.error; $("step-submit").disabled = false; }
  } catch (e) {
    $("message").textContent = "The answer did not reach the study; try again.";
    $("step-submit").disabled = false;
  } finally { sending = false; }
}
function render(s) {
  $("progress").textContent = s.num_rounds > 0 && s.phase === "query" ? `Round ${s.round} of ${s.num_rounds}` : "";
  if (s.phase === "step") {
    buttons(false);
    renderStep(s.step);
  } else if (s.phase === "query") {
    const key = `${s.session}/${s.round}`;
    const same = shown && shown.round === s.round && shown.session === s.session;
    if (!same && loading !== key) loadRound(s);
    // The rendered pictures come after the drawings, when the domain has them.
    if (same && s.pictures === "ready" && !shown.pictures) {
      shown.pictures = true;
      for (const o of ["a", "b"]) {
        $("picture-" + o).innerHTML = `<img alt="rendered view of ${o.toUpperCase()}" src="/api/query/${s.round}/${o}.png">`;
      }
    }
  } else if (s.phase === "waiting") {
    show("waiting");
    buttons(false);
    $("waited").textContent = (s.waited_ms / 1000).toFixed(1) + " s";
  } else {
    show("end");
    buttons(false);
    $("progress").textContent = "";
    $("end").textContent = s.message;
    document.body.dataset.ended = "1";
  }
}
async function poll() {
  try {
    render(await (await fetch("/api/state", {cache: "no-store"})).json());
  } catch (e) {
    $("message").textContent = "Lost contact with the collector; retrying...";
  }
  if (!document.body.dataset.ended) setTimeout(poll, 200);
}
async function choose(choice) {
  if (!shown || shown.answered || sending) return;
  sending = true;
  buttons(false);
  const now = performance.now();
  const response_ms = now - shown.t0;
  try {
    const r = await fetch("/api/answer", {method: "POST", headers: {"Content-Type": "application/json"},
      body: JSON.stringify({round: shown.round, choice, response_ms, session: shown.session})});
    const reply = await r.json();
    if (r.ok) {
      shown.answered = true;
      window.credTimings.push({round: shown.round, clicked: now});
      $("message").textContent = "";
      show("waiting");
    }
    else { $("message").textContent = reply.error; if (!reply.closed) buttons(true); }
  } catch (e) {
    $("message").textContent = "The answer did not reach the collector; try again.";
    buttons(true);
  } finally { sending = false; }
}
$("choose-a").addEventListener("click", () => choose("A"));
$("choose-b").addEventListener("click", () => choose("B"));
document.addEventListener("keydown", (e) => {
  if (e.key === "a" || e.key === "A" || e.key === "ArrowLeft") choose("A");
  else if (e.key === "b" || e.key === "B" || e.key === "ArrowRight") choose("B");
});
poll();
</script>
</body></html>
)html";

// Paths and names may hold bytes that are not UTF-8 (a fuzzer found one in
// a path echoed by an error): replaced, as dump() would otherwise throw.
HttpReply Json(int status, const nlohmann::json& body) {
  return {status, "application/json",
          body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)};
}

HttpReply Error(int status, const std::string& message, bool closed = false) {
  return Json(status, {{"error", message}, {"closed", closed}});
}

// "K" → K when it is a round number (1..10^6), else nullopt.
std::optional<int> ParseRound(const std::string& text) {
  if (text.empty() || text.size() > 7) return std::nullopt;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  const int round = std::atoi(text.c_str());
  return round >= 1 ? std::optional<int>(round) : std::nullopt;
}

}  // namespace

WebPage::WebPage(Options options) : options_(std::move(options)) {}

void WebPage::NewSession() {
  std::lock_guard<std::mutex> lock(mutex_);
  phase_ = Phase::kWaiting;
  query_.reset();
  answer_.reset();
  previous_answer_.reset();
  ++session_;
  end_message_.clear();
  waiting_since_ = std::chrono::steady_clock::now();
}

void WebPage::ShowStep(WebStep step) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (phase_ == Phase::kEnded) return;
  if (step_ && step_->id == step.id && step_answer_) return;  // answered already
  step_ = std::move(step);
  step_answer_.reset();
  phase_ = Phase::kStep;
}

std::optional<WebStepAnswer> WebPage::WaitForStep(int id, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return closed_ || (step_answer_ && step_answer_->id == id); });
  if (step_answer_ && step_answer_->id == id) return step_answer_;
  return std::nullopt;
}

void WebPage::Show(WebQuery q) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (phase_ == Phase::kEnded) return;
  if (query_ && query_->round == q.round && answer_) return;  // a re-sent query, answered
  if (query_ && query_->round != q.round) previous_answer_ = answer_;
  query_ = std::move(q);
  answer_.reset();
  phase_ = Phase::kQuery;
}

void WebPage::SetPictures(int round, std::string png_a, std::string png_b) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!query_ || query_->round != round) return;
  const bool none = png_a.empty() || png_b.empty();
  query_->pictures = none ? WebQuery::Pictures::kNone : WebQuery::Pictures::kReady;
  query_->png_a = none ? "" : std::move(png_a);
  query_->png_b = none ? "" : std::move(png_b);
}

void WebPage::ShowWaiting() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (phase_ == Phase::kEnded) return;
  phase_ = Phase::kWaiting;
  waiting_since_ = std::chrono::steady_clock::now();
}

void WebPage::ShowEnd(const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  phase_ = Phase::kEnded;
  end_message_ = message;
}

std::optional<WebAnswer> WebPage::WaitForAnswer(int round, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return closed_ || (answer_ && answer_->round == round); });
  if (answer_ && answer_->round == round) return answer_;
  return std::nullopt;
}

bool WebPage::WaitUntilEndSeen(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (phase_ != Phase::kEnded) return false;
  return cv_.wait_for(lock, timeout, [&] { return end_seen_; });
}

void WebPage::Close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

int64_t WebPage::refused() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return refused_;
}

HttpReply WebPage::Handle(const std::string& method, const std::string& raw_path,
                          const std::string& body) {
  const std::string path = raw_path.substr(0, raw_path.find('?'));
  const bool get = method == "GET" || method == "HEAD";
  if (path == "/" || path == "/index.html") {
    if (!get) return Error(405, "use GET for " + path);
    return {200, "text/html; charset=utf-8", kPageHtml};
  }
  if (path == "/api/state") {
    if (!get) return Error(405, "use GET for " + path);
    return State();
  }
  if (path == "/api/answer") {
    if (method != "POST") return Error(405, "use POST for " + path);
    return TakeAnswer(body);
  }
  if (path == "/api/step") {
    if (method != "POST") return Error(405, "use POST for " + path);
    return TakeStep(body);
  }
  const std::string prefix = "/api/query/";
  if (path.compare(0, prefix.size(), prefix) == 0) {
    if (!get) return Error(405, "use GET for " + path);
    // /api/query/K/{a,b}.{svg,png}
    const std::string rest = path.substr(prefix.size());
    const size_t slash = rest.find('/');
    const std::string file = slash == std::string::npos ? "" : rest.substr(slash + 1);
    const auto round = ParseRound(rest.substr(0, slash));
    if (!round || (file != "a.svg" && file != "b.svg" && file != "a.png" && file != "b.png")) {
      return Error(404, "no such drawing: " + path);
    }
    return Drawing(*round, file[0], file.substr(2) == "png");
  }
  return Error(404, "no such page: " + path);
}

HttpReply WebPage::State() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json s;
  s["phase"] = phase_ == Phase::kQuery     ? "query"
               : phase_ == Phase::kWaiting ? "waiting"
               : phase_ == Phase::kStep    ? "step"
                                           : "ended";
  s["session"] = session_;
  if (phase_ == Phase::kStep) {
    nlohmann::json items = nlohmann::json::array();
    for (const WebStep::Item& i : step_->items) {
      items.push_back({{"questionnaire", i.questionnaire}, {"item", i.item}, {"label", i.label},
                       {"points", i.points}, {"low_label", i.low_label}, {"high_label", i.high_label}});
    }
    s["step"] = {{"id", step_->id},       {"kind", step_->kind},   {"title", step_->title},
                 {"text", step_->text},   {"error", step_->error}, {"button", step_->button},
                 {"ask_participant_id", step_->ask_participant_id}, {"items", items}};
  }
  s["round"] = query_ ? query_->round : 0;
  s["num_rounds"] = query_ ? query_->num_rounds : 0;
  s["waited_ms"] = phase_ == Phase::kWaiting
                       ? std::chrono::duration<double, std::milli>(
                             std::chrono::steady_clock::now() - waiting_since_)
                             .count()
                       : 0.0;
  s["message"] = end_message_;
  s["pictures"] = !query_ ? "none"
                  : query_->pictures == WebQuery::Pictures::kReady   ? "ready"
                  : query_->pictures == WebQuery::Pictures::kPending ? "pending"
                                                                     : "none";
  if (phase_ == Phase::kEnded && !end_seen_) {
    end_seen_ = true;
    cv_.notify_all();
  }
  nlohmann::json features = nlohmann::json::array();
  if (query_ && options_.show_features) {
    for (const WebQuery::Feature& f : query_->features) {
      features.push_back({{"name", f.name}, {"unit", f.unit}, {"a", f.a}, {"b", f.b}});
    }
  }
  s["features"] = features;
  return Json(200, s);
}

HttpReply WebPage::Drawing(int round, char option, bool png) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!query_ || query_->round != round || phase_ != Phase::kQuery) {
    return Error(404, "round " + std::to_string(round) + " is not open");
  }
  if (!png) return {200, "image/svg+xml", option == 'a' ? query_->svg_a : query_->svg_b};
  if (query_->pictures != WebQuery::Pictures::kReady) {
    return Error(404, query_->pictures == WebQuery::Pictures::kPending
                          ? "the picture of round " + std::to_string(round) + " is being rendered"
                          : "this domain has no rendered pictures");
  }
  return {200, "image/png", option == 'a' ? query_->png_a : query_->png_b};
}

HttpReply WebPage::TakeAnswer(const std::string& body) {
  const nlohmann::json request = nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
  std::lock_guard<std::mutex> lock(mutex_);
  const auto refuse = [&](int status, const std::string& message, bool closed = false) {
    ++refused_;
    return Error(status, message, closed);
  };
  if (!request.is_object() || !request.contains("round") || !request["round"].is_number_integer() ||
      !request.contains("choice") || !request["choice"].is_string()) {
    return refuse(400, "an answer is {\"round\": K, \"choice\": \"A\" or \"B\", \"response_ms\": T}");
  }
  const auto round = request["round"].get<int64_t>();
  const std::string choice = request["choice"].get<std::string>();
  if (choice != "A" && choice != "B") return refuse(400, "choice must be \"A\" or \"B\"");
  double response_ms = 0;
  if (request.contains("response_ms")) {
    if (!request["response_ms"].is_number()) return refuse(400, "response_ms must be a number");
    response_ms = request["response_ms"].get<double>();
    if (!std::isfinite(response_ms) || response_ms < 0 || response_ms > 1e9) {
      return refuse(400, "response_ms must be between 0 and 10^9");
    }
  }
  if (phase_ == Phase::kEnded) return refuse(409, "the session is over", true);
  if (!query_) return refuse(409, "no question is open yet");
  if (request.contains("session") &&
      (!request["session"].is_number_integer() || request["session"].get<int64_t>() != session_)) {
    return refuse(409, "that answer was for an earlier session; reload the page");
  }
  const int sign = choice == "A" ? 1 : -1;
  if (round != query_->round) {
    if (previous_answer_ && previous_answer_->round == round) {
      // The round just closed: the same answer again (a retry whose reply was
      // lost) is acknowledged; another says which answer it had.
      if (previous_answer_->choice == sign) return Json(200, {{"accepted", true}, {"repeat", true}});
      return refuse(409, "round " + std::to_string(round) + " was already answered " +
                             (previous_answer_->choice > 0 ? "A" : "B") + " (the open round is " +
                             std::to_string(query_->round) + ")");
    }
    return refuse(409, "round " + std::to_string(round) + " is not open (the open round is " +
                           std::to_string(query_->round) + "); reload the page");
  }
  if (answer_) {
    if (answer_->choice == sign) {
      return Json(200, {{"accepted", true}, {"repeat", true}});  // idempotent
    }
    return refuse(409, "round " + std::to_string(round) + " was already answered " +
                           (answer_->choice > 0 ? "A" : "B"));
  }
  answer_ = WebAnswer{static_cast<int>(round), sign, response_ms};
  phase_ = Phase::kWaiting;
  waiting_since_ = std::chrono::steady_clock::now();
  cv_.notify_all();
  return Json(200, {{"accepted", true}, {"repeat", false}});
}

HttpReply WebPage::TakeStep(const std::string& body) {
  const nlohmann::json request = nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
  std::lock_guard<std::mutex> lock(mutex_);
  const auto refuse = [&](int status, const std::string& message) {
    ++refused_;
    return Error(status, message);
  };
  if (!request.is_object() || !request.contains("id") || !request["id"].is_number_integer()) {
    return refuse(400, "a step's answer is {\"id\": N, \"participant_id\": \"...\", \"values\": "
                       "[{\"questionnaire\": Q, \"item\": I, \"value\": V}, ...]}");
  }
  if (phase_ == Phase::kEnded) return refuse(409, "the study is over");
  if (!step_ || request["id"].get<int64_t>() != step_->id) {
    return refuse(409, "that step is not open; reload the page");
  }
  WebStepAnswer answer;
  answer.id = step_->id;
  if (request.contains("participant_id")) {
    if (!request["participant_id"].is_string()) return refuse(400, "participant_id must be a string");
    answer.participant_id = request["participant_id"].get<std::string>();
    if (answer.participant_id.size() > 64) return refuse(400, "a participant id has at most 64 characters");
    for (const char c : answer.participant_id) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') {
        return refuse(400, "a participant id has only letters, digits, '-', '_' and '.'");
      }
    }
  }
  const nlohmann::json values = request.contains("values") ? request["values"] : nlohmann::json::array();
  if (!values.is_array() || values.size() != step_->items.size()) {
    return refuse(400, "answer every question: " + std::to_string(step_->items.size()) +
                           " values expected");
  }
  for (size_t i = 0; i < values.size(); ++i) {
    const WebStep::Item& item = step_->items[i];
    const nlohmann::json& v = values[i];
    if (!v.is_object() || !v.contains("questionnaire") || !v.contains("item") ||
        !v.contains("value") || v["questionnaire"] != item.questionnaire || v["item"] != item.item ||
        !v["value"].is_number_integer()) {
      return refuse(400, "value " + std::to_string(i + 1) + " must rate '" + item.label + "'");
    }
    const int64_t value = v["value"].get<int64_t>();
    if (value < 1 || value > item.points) {
      return refuse(400, "'" + item.label + "' is rated 1.." + std::to_string(item.points));
    }
    answer.values.push_back({item.questionnaire, item.item, static_cast<int>(value)});
  }
  if (step_answer_) {
    const bool same = step_answer_->participant_id == answer.participant_id &&
                      std::equal(step_answer_->values.begin(), step_answer_->values.end(),
                                 answer.values.begin(), answer.values.end(),
                                 [](const WebStepAnswer::Value& a, const WebStepAnswer::Value& b) {
                                   return a.value == b.value;
                                 });
    if (same) return Json(200, {{"accepted", true}, {"repeat", true}});  // idempotent
    return refuse(409, "this step was already answered otherwise");
  }
  step_answer_ = std::move(answer);
  phase_ = Phase::kWaiting;
  waiting_since_ = std::chrono::steady_clock::now();
  cv_.notify_all();
  return Json(200, {{"accepted", true}, {"repeat", false}});
}

}  // namespace cred
