#include "services/recorder/session_replay.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "common/check.h"
#include "common/testing/temp_dir.h"

namespace cred {
namespace {

// A stored session with raw messages on three channels, 10 ms apart.
struct RecordedSession {
  explicit RecordedSession(const std::string& path) : store(SessionStore::Open(path)) {
    SessionRecord s;
    s.id = "replayed";
    s.domain = "navigation";
    s.method = "CRED";
    s.feature_names = {"length", "grass"};
    s.theta_dim = 1;
    s.num_rounds = 1;
    store.UpsertSession(s);
    const char* channels[] = {"CRED_SESSION_START", "CRED_BELIEF", "CRED_HEARTBEAT"};
    for (int i = 0; i < 9; ++i) {
      RawMessage m;
      m.session_id = "replayed";
      m.channel = channels[i % 3];
      m.utime = 1'700'000'000'000'000 + 10'000 * i;
      m.bytes = {static_cast<uint8_t>(i), 0xAB, static_cast<uint8_t>(100 + i)};
      sent.push_back(m);
    }
    store.AppendMessages(sent);
  }
  SessionStore store;
  std::vector<RawMessage> sent;
};

struct Received {
  std::mutex mutex;
  std::vector<std::pair<std::string, std::vector<uint8_t>>> messages;
};

TEST(SessionReplayTest, RepublishesEveryStoredMessageInOrderUnchanged) {
  const testing::TempDir dir("cred_replay_test");
  RecordedSession recorded(dir.File("s.db"));
  LcmTransport transport("memq://");
  Received received;
  transport.Subscribe("CRED_.*", [&](const RawView& raw) {
    std::lock_guard<std::mutex> lock(received.mutex);
    received.messages.emplace_back(std::string(raw.channel), std::vector<uint8_t>(raw.data, raw.data + raw.size));
  });
  transport.Start();
  SessionReplay::Options options;
  options.speed = 0.0;
  const SessionReplay::Summary summary =
      SessionReplay(options).Replay(recorded.store, "replayed", transport);
  EXPECT_EQ(summary.messages, 9);
  EXPECT_EQ(summary.skipped, 0);
  EXPECT_EQ(summary.bytes, 27);
  EXPECT_NEAR(summary.recorded_s, 0.08, 1e-9);
  EXPECT_EQ(summary.per_channel.at("CRED_BELIEF"), 3);
  for (int wait = 0; wait < 200; ++wait) {
    {
      std::lock_guard<std::mutex> lock(received.mutex);
      if (received.messages.size() == 9) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  transport.Stop();
  ASSERT_EQ(received.messages.size(), 9u);
  for (size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(received.messages[i].first, recorded.sent[i].channel) << i;
    EXPECT_EQ(received.messages[i].second, recorded.sent[i].bytes) << i;
  }
}

TEST(SessionReplayTest, SendsOnlyMatchingChannels) {
  const testing::TempDir dir("cred_replay_test");
  RecordedSession recorded(dir.File("s.db"));
  LcmTransport transport("memq://");
  SessionReplay::Options options;
  options.speed = 0.0;
  options.channels = "CRED_BELIEF|CRED_HEARTBEAT";
  const SessionReplay::Summary summary = SessionReplay(options).Replay(recorded.store, "replayed", transport);
  EXPECT_EQ(summary.messages, 6);
  EXPECT_EQ(summary.skipped, 3);
  EXPECT_EQ(summary.per_channel.count("CRED_SESSION_START"), 0u);
}

TEST(SessionReplayTest, AStopRequestEndsTheReplay) {
  const testing::TempDir dir("cred_replay_test");
  RecordedSession recorded(dir.File("s.db"));
  LcmTransport transport("memq://");
  SessionReplay::Options options;
  options.speed = 1e-3;  // 10 ms apart become 10 s apart, capped to 2 s
  std::atomic<bool> stop{true};
  const SessionReplay::Summary summary =
      SessionReplay(options).Replay(recorded.store, "replayed", transport, &stop);
  EXPECT_TRUE(summary.stopped);
  EXPECT_LE(summary.messages, 1);
}

TEST(SessionReplayTest, RejectsBadOptionsAndUnknownSessions) {
  SessionReplay::Options bad;
  bad.speed = -1.0;
  EXPECT_THROW(SessionReplay{bad}, InvalidArgument);
  bad.speed = std::nan("");
  EXPECT_THROW(SessionReplay{bad}, InvalidArgument);
  bad = SessionReplay::Options();
  bad.max_gap_s = -2.0;
  EXPECT_THROW(SessionReplay{bad}, InvalidArgument);
  bad = SessionReplay::Options();
  bad.channels = "CRED_(";
  EXPECT_THROW(SessionReplay{bad}, InvalidArgument);

  const testing::TempDir dir("cred_replay_test");
  RecordedSession recorded(dir.File("s.db"));
  LcmTransport transport("memq://");
  const SessionReplay replay{SessionReplay::Options()};
  EXPECT_THROW(replay.Replay(recorded.store, "no-such-session", transport), InvalidArgument);
  SessionRecord silent;
  silent.id = "silent";
  silent.domain = "navigation";
  silent.method = "CRED";
  silent.feature_names = {"length"};
  silent.theta_dim = 1;
  silent.num_rounds = 1;
  recorded.store.UpsertSession(silent);
  EXPECT_THROW(replay.Replay(recorded.store, "silent", transport), InvalidArgument);
}

}  // namespace
}  // namespace cred
