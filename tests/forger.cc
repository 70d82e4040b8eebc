// cred-forger: a process on the session's LCM network that is not part of
// the session (it has no key), for tests/fault_injection.sh's "forged" trial.
// It learns the session from what it hears (signatures authenticate, they do
// not hide: it strips them), then, until killed, publishes every 20 ms:
// the opposite answer to the open query, a ROUND of the open round with
// another environment and accuracy, a QUERY of the next round, a second
// SESSION_START, a SESSION_END (aborted), PLAN_RESULTs for recent request ids,
// a heartbeat of a ghost worker with the session's fingerprint, and verbatim
// replays of signed messages it captured. Each under the sender name of the
// role that may send it. None of it may change the session (docs/security.md).

#include <CLI/CLI.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "services/wire/channels.h"
#include "services/wire/message_authenticator.h"
#include "services/wire/messages.h"
#include "services/wire/transport.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

// Decodes bytes that may carry a signature trailer (stripped first).
template <class T>
std::optional<T> Decode(const cred::RawView& raw) {
  T m{};
  for (size_t strip : {cred::MessageAuthenticator::kTrailerBytes, size_t{0}}) {
    if (raw.size < strip) continue;
    if (m.decode(raw.data, 0, static_cast<int>(raw.size - strip)) ==
        static_cast<int>(raw.size - strip)) {
      return m;
    }
  }
  return std::nullopt;
}

struct Learned {
  std::mutex mutex;
  std::optional<cred::session_start_t> start;
  std::optional<cred::query_t> query;
  std::vector<int64_t> request_ids;
  std::deque<std::pair<std::string, std::vector<uint8_t>>> captured;  // signed bytes
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cred-forger: publishes forged and replayed CRED messages, without the session "
               "key, until SIGTERM (a test helper)"};
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  app.add_option("--lcm-url", url, "LCM URL of the session")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  cred::LcmTransport transport(url);  // no key: it has none
  Learned learned;
  const auto capture = [&](const cred::RawView& raw) {
    std::lock_guard<std::mutex> lock(learned.mutex);
    if (learned.captured.size() < 64) {
      learned.captured.emplace_back(std::string(raw.channel),
                                    std::vector<uint8_t>(raw.data, raw.data + raw.size));
    }
  };
  transport.Subscribe(cred::channels::kSessionStart, [&](const cred::RawView& raw) {
    capture(raw);
    if (auto m = Decode<cred::session_start_t>(raw)) {
      std::lock_guard<std::mutex> lock(learned.mutex);
      learned.start = *m;
    }
  });
  transport.Subscribe(cred::channels::kQuery, [&](const cred::RawView& raw) {
    capture(raw);
    if (auto m = Decode<cred::query_t>(raw)) {
      std::lock_guard<std::mutex> lock(learned.mutex);
      learned.query = *m;
    }
  });
  transport.Subscribe(cred::channels::kPlanRequest, [&](const cred::RawView& raw) {
    if (auto m = Decode<cred::plan_request_t>(raw)) {
      std::lock_guard<std::mutex> lock(learned.mutex);
      learned.request_ids.push_back(m->request_id);
      if (learned.request_ids.size() > 16) learned.request_ids.erase(learned.request_ids.begin());
    }
  });
  for (const char* channel : {cred::channels::kPreference, cred::channels::kRound,
                              cred::channels::kBelief, cred::channels::kAck}) {
    transport.Subscribe(channel, capture);
  }
  transport.Start();

  cred::HeaderStamper designer(cred::kDesignerSender), collector(cred::kCollectorSender),
      worker("worker-0"), ghost("ghost-worker");
  int64_t published = 0;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::lock_guard<std::mutex> lock(learned.mutex);
    if (!learned.start) continue;
    const cred::session_start_t& start = *learned.start;
    const std::string& session = start.header.session_id;
    try {
      if (learned.query) {
        const cred::query_t& q = *learned.query;
        const int round = q.header.round;
        cred::preference_t answer{};
        answer.header = collector.Make(session, round);
        answer.answer = cred::preference_t::PREFER_B;  // and A, below: one of them is wrong
        answer.source = "simulated";
        transport.Publish(cred::channels::kPreference, answer);
        answer.header = collector.Make(session, round);
        answer.answer = cred::preference_t::PREFER_A;
        transport.Publish(cred::channels::kPreference, answer);

        cred::round_t r{};
        r.header = designer.Make(session, round);
        r.method = q.method;
        r.theta_dim = q.theta_dim;
        r.theta = std::vector<double>(q.theta.size(), 0.123);
        r.num_features = q.a.num_features;
        r.features_a = q.a.features;
        r.features_b = q.b.features;
        r.info_gain = 0.5;
        r.answer = 1;
        r.belief_mean = std::vector<double>(q.a.features.size(), -0.1);
        r.has_accuracy = true;
        r.accuracy = -0.999;
        transport.Publish(cred::channels::kRound, r);

        cred::query_t next = q;
        next.header = designer.Make(session, round + 1);
        for (double& f : next.a.features) f += 1.0;
        transport.Publish(cred::channels::kQuery, next);
      }
      cred::session_start_t other = start;
      other.header = designer.Make(session, 0);
      other.num_rounds = start.num_rounds + 5;
      transport.Publish(cred::channels::kSessionStart, other);
      other.header = designer.Make("forged-" + session, 0);
      transport.Publish(cred::channels::kSessionStart, other);

      cred::session_end_t end{};
      end.header = designer.Make(session, 1);
      end.why = cred::session_end_t::WHY_ABORTED;
      end.detail = "forged";
      transport.Publish(cred::channels::kSessionEnd, end);

      for (int64_t id : learned.request_ids) {
        cred::plan_result_t result{};
        result.header = worker.Make(session, 1);
        result.request_id = id;
        result.worker_id = "worker-0";
        result.error = "forged failure";
        transport.Publish(cred::channels::kPlanResult, result);
      }

      cred::heartbeat_t beat{};
      beat.header = ghost.Make("", 0);
      beat.role = cred::kPlannerWorkerRole;
      beat.worker_id = "ghost-worker";
      beat.domain = start.domain;
      beat.fingerprint = start.fingerprint;
      beat.state = cred::heartbeat_t::STATE_IDLE;
      transport.Publish(cred::channels::kHeartbeat, beat);

      // Replays: signed messages of the session, verbatim.
      for (const auto& [channel, bytes] : learned.captured) {
        transport.Publish(channel, bytes.data(), bytes.size());
      }
      published += 8 + static_cast<int64_t>(learned.captured.size());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cred-forger: %s\n", e.what());
    }
  }
  transport.Stop();
  std::printf("cred-forger: published %lld forged or replayed messages\n",
              static_cast<long long>(published));
  return 0;
}
