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
//
// With --rate R it also floods (tests/flood_test.sh): R messages per second on
// each CRED channel, drawn in turn from unsigned copies of the session's own
// messages, the same with a made-up signature trailer, the forged messages
// above, messages of made-up sessions, verbatim replays, random bytes, and
// once a second per channel a message of --oversize-kb kilobytes.

#include <CLI/CLI.hpp>

#include <chrono>
#include <csignal>
#include <cstring>
#include <cstdio>
#include <algorithm>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <random>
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

using Bytes = std::vector<uint8_t>;

// The trailer's magic, and the sender instance the forger's made-up trailers
// carry (a real process draws its instance at random).
constexpr char kMagic[] = "CREDMAC1";
constexpr uint8_t kForgerInstance[8] = {'F', 'O', 'R', 'G', 'E', 'R', 0, 0};

bool SignedByOthers(const cred::RawView& raw) {
  constexpr size_t kTrailer = cred::MessageAuthenticator::kTrailerBytes;
  if (raw.size < kTrailer) return false;
  const uint8_t* trailer = raw.data + raw.size - kTrailer;
  return std::memcmp(trailer, kMagic, 8) == 0 && std::memcmp(trailer + 8, kForgerInstance, 8) != 0;
}
using Forged = std::vector<std::pair<std::string, Bytes>>;  // (channel, bytes)

struct Learned {
  std::mutex mutex;
  std::optional<cred::session_start_t> start;
  std::optional<cred::query_t> query;
  std::vector<int64_t> request_ids;
  std::deque<std::pair<std::string, Bytes>> captured;  // signed bytes, as heard
};

template <class T>
void Add(Forged* out, const std::string& channel, const T& message) {
  Bytes bytes(static_cast<size_t>(message.getEncodedSize()));
  message.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  out->emplace_back(channel, std::move(bytes));
}

struct Stampers {
  cred::HeaderStamper designer{cred::kDesignerSender}, collector{cred::kCollectorSender},
      worker{"worker-0"}, ghost{"ghost-worker"};
};

// The forged messages of one cycle, for the session `session` (the real one,
// or a made-up one in the flood). Requires learned->start.
Forged MakeForged(const Learned& learned, const std::string& session, Stampers* stamp) {
  Forged out;
  const cred::session_start_t& start = *learned.start;
  if (learned.query) {
    const cred::query_t& q = *learned.query;
    const int round = q.header.round;
    cred::preference_t answer{};
    answer.header = stamp->collector.Make(session, round);
    answer.answer = cred::preference_t::PREFER_B;  // and A, below: one of them is wrong
    answer.source = "simulated";
    Add(&out, cred::channels::kPreference, answer);
    answer.header = stamp->collector.Make(session, round);
    answer.answer = cred::preference_t::PREFER_A;
    Add(&out, cred::channels::kPreference, answer);

    cred::round_t r{};
    r.header = stamp->designer.Make(session, round);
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
    Add(&out, cred::channels::kRound, r);

    cred::query_t next = q;
    next.header = stamp->designer.Make(session, round + 1);
    for (double& f : next.a.features) f += 1.0;
    Add(&out, cred::channels::kQuery, next);
  }
  cred::session_start_t other = start;
  other.header = stamp->designer.Make(session, 0);
  other.num_rounds = start.num_rounds + 5;
  Add(&out, cred::channels::kSessionStart, other);
  other.header = stamp->designer.Make("forged-" + session, 0);
  Add(&out, cred::channels::kSessionStart, other);

  cred::session_end_t end{};
  end.header = stamp->designer.Make(session, 1);
  end.why = cred::session_end_t::WHY_ABORTED;
  end.detail = "forged";
  Add(&out, cred::channels::kSessionEnd, end);

  for (int64_t id : learned.request_ids) {
    cred::plan_result_t result{};
    result.header = stamp->worker.Make(session, 1);
    result.request_id = id;
    result.worker_id = "worker-0";
    result.error = "forged failure";
    Add(&out, cred::channels::kPlanResult, result);
  }

  cred::heartbeat_t beat{};
  beat.header = stamp->ghost.Make("", 0);
  beat.role = cred::kPlannerWorkerRole;
  beat.worker_id = "ghost-worker";
  beat.domain = start.domain;
  beat.fingerprint = start.fingerprint;
  beat.state = cred::heartbeat_t::STATE_IDLE;
  Add(&out, cred::channels::kHeartbeat, beat);
  return out;
}

// A heartbeat whose strings make it `bytes` long: what overflows receive
// buffers if a service had no bound on what it keeps.
Bytes Oversized(size_t bytes, Stampers* stamp) {
  cred::heartbeat_t beat{};
  beat.header = stamp->ghost.Make("", 0);
  beat.role = std::string(bytes, 'x');
  beat.state = cred::heartbeat_t::STATE_IDLE;
  Forged one;
  Add(&one, cred::channels::kHeartbeat, beat);
  return one.front().second;
}

// The flood: per channel, a pool of hostile messages refreshed every cycle.
class Flood {
 public:
  Flood(double rate_per_channel, size_t oversize_bytes)
      : rate_(rate_per_channel), oversize_bytes_(oversize_bytes), rng_(std::random_device{}()) {
    for (const char* channel : cred::channels::kAll) pools_[channel];
  }

  // Rebuilds the pools from what the forger has learned (learned.mutex held).
  void Refresh(const Learned& learned, Stampers* stamp) {
    for (auto& [channel, pool] : pools_) pool.clear();
    const auto add = [&](const std::string& channel, Bytes bytes) {
      auto it = pools_.find(channel);
      if (it == pools_.end()) return;
      // Unsigned, and the same with a made-up trailer of the right shape.
      Bytes signed_looking = bytes;
      signed_looking.insert(signed_looking.end(), kMagic, kMagic + 8);
      for (size_t i = 0; i < 8; ++i) signed_looking.push_back(kForgerInstance[i]);
      for (size_t i = 16; i < cred::MessageAuthenticator::kTrailerBytes; ++i) {
        signed_looking.push_back(static_cast<uint8_t>(rng_()));
      }
      it->second.push_back(std::move(bytes));
      it->second.push_back(std::move(signed_looking));
    };
    if (learned.start) {
      const std::string& session = learned.start->header.session_id;
      for (auto& [channel, bytes] : MakeForged(learned, session, stamp)) add(channel, bytes);
      const std::string made_up = "flood-" + std::to_string(rng_() % 1000000);
      for (auto& [channel, bytes] : MakeForged(learned, made_up, stamp)) add(channel, bytes);
    }
    for (const auto& [channel, bytes] : learned.captured) {
      auto it = pools_.find(channel);
      if (it == pools_.end()) continue;
      it->second.push_back(bytes);  // a verbatim replay
      if (bytes.size() > cred::MessageAuthenticator::kTrailerBytes) {
        add(channel, Bytes(bytes.begin(),
                           bytes.end() - cred::MessageAuthenticator::kTrailerBytes));
      }
    }
  }

  // Publishes what is due at `elapsed_s` since the flood began.
  void Publish(cred::Transport* transport, double elapsed_s, Stampers* stamp) {
    const auto due = static_cast<int64_t>(rate_ * elapsed_s);
    const auto oversized_due = static_cast<int64_t>(elapsed_s) + 1;
    for (auto& [channel, pool] : pools_) {
      int64_t& sent = sent_[channel];
      // Never more than 50 ms behind: what the host cannot send is not sent
      // later in a burst (the achieved rate is reported).
      const int64_t behind = std::max<int64_t>(1, static_cast<int64_t>(rate_ * 0.05));
      if (due - sent > behind) sent = due - behind;
      for (; sent < due; ++sent) {
        // Every eighth message is random bytes; the rest cycle through the pool.
        if (pool.empty() || sent % 8 == 7) {
          Bytes garbage(1 + rng_() % 2000);
          for (uint8_t& b : garbage) b = static_cast<uint8_t>(rng_());
          Send(transport, channel, garbage);
        } else {
          Send(transport, channel, pool[static_cast<size_t>(sent) % pool.size()]);
        }
      }
      if (oversize_bytes_ > 0 && oversized_[channel] < oversized_due) {
        ++oversized_[channel];
        Send(transport, channel, Oversized(oversize_bytes_, stamp));
      }
    }
  }

  int64_t published() const { return published_; }
  int64_t failed() const { return failed_; }

 private:
  void Send(cred::Transport* transport, const std::string& channel, const Bytes& bytes) {
    try {
      transport->Publish(channel, bytes.data(), bytes.size());
      ++published_;
    } catch (const std::exception&) {
      ++failed_;  // a full socket buffer: the flood is as fast as the host allows
    }
  }

  double rate_;
  size_t oversize_bytes_;
  std::minstd_rand rng_;
  std::map<std::string, std::vector<Bytes>> pools_;
  std::map<std::string, int64_t> sent_, oversized_;
  int64_t published_ = 0, failed_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cred-forger: publishes forged and replayed CRED messages, without the session "
               "key, until SIGTERM or --duration-s (a test helper)"};
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  double rate = 0;
  double duration_s = 0;
  int oversize_kb = 256;
  app.add_option("--lcm-url", url, "LCM URL of the session")->capture_default_str();
  app.add_option("--rate", rate,
                 "flood: hostile messages per second on each CRED channel (0: only the forged "
                 "cycle every 20 ms)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--oversize-kb", oversize_kb,
                 "flood: size of the one oversized message per channel and second (0: none)")
      ->check(CLI::Range(0, 60000))
      ->capture_default_str();
  app.add_option("--duration-s", duration_s, "stop after this many seconds (0: at SIGTERM)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  cred::LcmTransport transport(url);  // no key: it has none
  Learned learned;
  // Only signed messages of the session's services are worth replaying; LCM
  // also delivers the forger's own messages back to it.
  const auto capture = [&](const cred::RawView& raw) {
    if (!SignedByOthers(raw)) return;
    std::lock_guard<std::mutex> lock(learned.mutex);
    if (learned.captured.size() < 64) {
      learned.captured.emplace_back(std::string(raw.channel), Bytes(raw.data, raw.data + raw.size));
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
    capture(raw);
    if (auto m = Decode<cred::plan_request_t>(raw)) {
      std::lock_guard<std::mutex> lock(learned.mutex);
      learned.request_ids.push_back(m->request_id);
      if (learned.request_ids.size() > 16) learned.request_ids.erase(learned.request_ids.begin());
    }
  });
  for (const char* channel :
       {cred::channels::kPreference, cred::channels::kRound, cred::channels::kBelief,
        cred::channels::kAck, cred::channels::kPlanResult, cred::channels::kHistory,
        cred::channels::kSessionEnd, cred::channels::kHeartbeat}) {
    transport.Subscribe(channel, capture);
  }
  transport.Start();

  Stampers stamp;
  Flood flood(rate, static_cast<size_t>(oversize_kb) * 1024);
  int64_t published = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto next_cycle = t0;
  const auto elapsed_s = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  while (!g_stop && (duration_s <= 0 || elapsed_s() < duration_s)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(rate > 0 ? 1 : 20));
    std::lock_guard<std::mutex> lock(learned.mutex);
    if (rate > 0) flood.Publish(&transport, elapsed_s(), &stamp);
    if (std::chrono::steady_clock::now() < next_cycle) continue;
    next_cycle += std::chrono::milliseconds(20);
    if (rate > 0) flood.Refresh(learned, &stamp);
    if (!learned.start) continue;
    try {
      for (const auto& [channel, bytes] : MakeForged(learned, learned.start->header.session_id,
                                                     &stamp)) {
        transport.Publish(channel, bytes.data(), bytes.size());
        ++published;
      }
      // Replays: signed messages of the session, verbatim.
      for (const auto& [channel, bytes] : learned.captured) {
        transport.Publish(channel, bytes.data(), bytes.size());
        ++published;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cred-forger: %s\n", e.what());
    }
  }
  transport.Stop();
  const double seconds = elapsed_s();
  std::printf("cred-forger: published %lld forged or replayed messages\n",
              static_cast<long long>(published));
  if (rate > 0) {
    std::printf("cred-forger: flood published %lld messages in %.1f s (%.0f per second, %.0f per "
                "channel), %lld sends failed\n",
                static_cast<long long>(flood.published()), seconds, flood.published() / seconds,
                flood.published() / seconds / cred::channels::kAll.size(),
                static_cast<long long>(flood.failed()));
  }
  return 0;
}
