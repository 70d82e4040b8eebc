#include "services/wire/transport.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "services/wire/channels.h"

namespace cred {
namespace {

struct Error {
  std::string channel;
  std::string reason;
};

class TransportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    transport_.SetErrorHandler([this](const std::string& channel, const std::string& reason) {
      errors_.push_back({channel, reason});
    });
  }

  // Dispatches until nothing is pending.
  int Drain() {
    int n = 0;
    while (transport_.HandleOnce(0)) ++n;
    return n;
  }

  static preference_t Preference(int8_t answer) {
    preference_t m{};
    m.header.session_id = "s1";
    m.header.round = 3;
    m.header.seq = 7;
    m.header.utime = 42;
    m.header.sender = "terminal";
    m.answer = answer;
    m.source = "terminal";
    m.response_ms = 1234.5;
    return m;
  }

  static std::vector<uint8_t> Encode(const belief_t& m) {
    std::vector<uint8_t> bytes(static_cast<size_t>(m.getEncodedSize()));
    m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    return bytes;
  }

  static belief_t Belief() {
    belief_t m{};
    m.header.session_id = "s1";
    m.header.sender = "belief";
    m.num_samples = 2;
    m.dim = 3;
    m.samples = {{0.1f, 0.2f, 0.3f}, {-0.1f, -0.2f, -0.3f}};
    m.mean = {0, 0, 0};
    m.acceptance_rate = 0.3;
    return m;
  }

  LcmTransport transport_{"memq://"};
  std::vector<Error> errors_;
};

TEST_F(TransportTest, RawRoundTrip) {
  std::vector<std::string> received;
  int64_t recv_utime = 0;
  transport_.Subscribe("CRED_TEST", [&](const RawView& raw) {
    received.emplace_back(reinterpret_cast<const char*>(raw.data), raw.size);
    EXPECT_EQ(raw.channel, "CRED_TEST");
    recv_utime = raw.recv_utime;
  });
  const std::string payload("abc\0def", 7);
  transport_.Publish("CRED_TEST", payload.data(), payload.size());
  transport_.Publish("CRED_OTHER", payload.data(), payload.size());
  EXPECT_EQ(Drain(), 1);  // memq drops messages nobody subscribed to
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received[0], payload);
  EXPECT_GT(recv_utime, 0);
}

TEST_F(TransportTest, TypedRoundTrip) {
  std::vector<preference_t> received;
  transport_.Subscribe<preference_t>(
      channels::kPreference,
      [&](const preference_t& m, const RawView& raw) {
        received.push_back(m);
        EXPECT_EQ(raw.size, static_cast<size_t>(m.getEncodedSize()));
      });
  transport_.Publish(channels::kPreference, Preference(-1));
  Drain();
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received[0].answer, -1);
  EXPECT_EQ(received[0].header.session_id, "s1");
  EXPECT_EQ(received[0].header.round, 3);
  EXPECT_EQ(received[0].header.seq, 7);
  EXPECT_EQ(received[0].source, "terminal");
  EXPECT_DOUBLE_EQ(received[0].response_ms, 1234.5);
  EXPECT_TRUE(errors_.empty());
}

TEST_F(TransportTest, MalformedBytesAreRejectedWithAReasonAndNeverReachTheHandler) {
  int calls = 0;
  transport_.Subscribe<belief_t>(channels::kBelief,
                                 [&](const belief_t&, const RawView&) { ++calls; });
  const std::vector<uint8_t> good = Encode(Belief());

  // Another type on the channel.
  const preference_t other = Preference(1);
  transport_.Publish(channels::kBelief, other);
  // Too short for a fingerprint.
  transport_.Publish(channels::kBelief, good.data(), 5);
  // Cut in the middle of the samples.
  transport_.Publish(channels::kBelief, good.data(), good.size() - 10);
  // Extra bytes after a complete message.
  std::vector<uint8_t> trailing = good;
  trailing.push_back(0);
  transport_.Publish(channels::kBelief, trailing.data(), trailing.size());
  // num_samples (first field after the header) set to -1: refused by
  // CheckEncoding before lcm-gen's decoder sees it (messages.h).
  const size_t header_bytes = static_cast<size_t>(Belief().header.getEncodedSize()) - 8;
  std::vector<uint8_t> negative = good;
  negative[8 + header_bytes] = 0xff;
  negative[8 + header_bytes + 1] = 0xff;
  transport_.Publish(channels::kBelief, negative.data(), negative.size());
  // Finally a good one: the subscription still works.
  transport_.Publish(channels::kBelief, good.data(), good.size());

  EXPECT_EQ(Drain(), 6);
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(errors_.size(), 5u);
  for (const Error& e : errors_) EXPECT_EQ(e.channel, channels::kBelief);
  EXPECT_NE(errors_[0].reason.find("fingerprint"), std::string::npos) << errors_[0].reason;
  EXPECT_NE(errors_[1].reason.find("truncated"), std::string::npos) << errors_[1].reason;
  EXPECT_NE(errors_[2].reason.find("truncated or inconsistent"), std::string::npos)
      << errors_[2].reason;
  EXPECT_NE(errors_[3].reason.find("after the message"), std::string::npos) << errors_[3].reason;
  EXPECT_NE(errors_[4].reason.find("out of range"), std::string::npos) << errors_[4].reason;
  EXPECT_EQ(transport_.errors_reported(), 5);
}

TEST_F(TransportTest, QueueCapacityIsSetExplicitly) {
  const SubscriptionId by_default = transport_.Subscribe("CRED_A", [](const RawView&) {});
  const SubscriptionId small = transport_.Subscribe("CRED_B", [](const RawView&) {}, 5);
  EXPECT_EQ(transport_.queue_capacity(by_default), Transport::kDefaultQueueCapacity);
  EXPECT_GT(Transport::kDefaultQueueCapacity, 30);  // LCM's default drops bursts
  EXPECT_EQ(transport_.queue_capacity(small), 5);
  EXPECT_THROW(transport_.Subscribe("CRED_C", [](const RawView&) {}, 0), InvalidArgument);
  EXPECT_THROW(transport_.queue_capacity(12345), InvalidArgument);
}

TEST_F(TransportTest, BurstBeyondLcmsDefaultQueueIsDelivered) {
  int calls = 0;
  transport_.Subscribe("CRED_BURST", [&](const RawView&) { ++calls; });
  const char byte = 'x';
  for (int i = 0; i < 500; ++i) transport_.Publish("CRED_BURST", &byte, 1);
  Drain();
  EXPECT_EQ(calls, 500);
}

TEST_F(TransportTest, InconsistentMessageIsNotPublished) {
  int calls = 0;
  transport_.Subscribe<belief_t>(channels::kBelief,
                                 [&](const belief_t&, const RawView&) { ++calls; });
  belief_t bad = Belief();
  bad.samples.pop_back();
  EXPECT_THROW(transport_.Publish(channels::kBelief, bad), InvalidArgument);
  EXPECT_THROW(transport_.Publish("", "x", 1), InvalidArgument);
  EXPECT_THROW(transport_.Publish(std::string(64, 'C'), "x", 1), InvalidArgument);
  Drain();
  EXPECT_EQ(calls, 0);
}

TEST_F(TransportTest, UnsubscribedHandlerIsNotCalled) {
  int calls = 0;
  const SubscriptionId id = transport_.Subscribe("CRED_U", [&](const RawView&) { ++calls; });
  const char byte = 'x';
  transport_.Publish("CRED_U", &byte, 1);
  transport_.Unsubscribe(id);  // the queued message must not reach the handler
  Drain();
  EXPECT_EQ(calls, 0);
  EXPECT_THROW(transport_.Unsubscribe(id), InvalidArgument);
}

TEST_F(TransportTest, HandlerMayUnsubscribeItself) {
  int calls = 0;
  SubscriptionId id = 0;
  id = transport_.Subscribe("CRED_SELF", [&](const RawView&) {
    ++calls;
    transport_.Unsubscribe(id);
  });
  const char byte = 'x';
  transport_.Publish("CRED_SELF", &byte, 1);
  transport_.Publish("CRED_SELF", &byte, 1);
  Drain();
  EXPECT_EQ(calls, 1);
}

TEST_F(TransportTest, ThrowingHandlerIsReportedAndDispatchGoesOn) {
  int calls = 0;
  transport_.Subscribe("CRED_T", [&](const RawView&) {
    ++calls;
    throw std::runtime_error("boom");
  });
  const char byte = 'x';
  transport_.Publish("CRED_T", &byte, 1);
  transport_.Publish("CRED_T", &byte, 1);
  Drain();
  EXPECT_EQ(calls, 2);
  ASSERT_EQ(errors_.size(), 2u);
  EXPECT_NE(errors_[0].reason.find("boom"), std::string::npos);
}

TEST_F(TransportTest, DispatchThreadDeliversConcurrentPublishes) {
  std::atomic<int> calls{0};
  std::atomic<int64_t> sum{0};
  transport_.Subscribe<preference_t>(channels::kPreference,
                                     [&](const preference_t& m, const RawView&) {
                                       ++calls;
                                       sum += m.header.seq;
                                     });
  transport_.Start();
  EXPECT_TRUE(transport_.running());
  EXPECT_THROW(transport_.HandleOnce(0), InvalidArgument);
  constexpr int kThreads = 4;
  constexpr int kPerThread = 200;
  std::vector<std::thread> publishers;
  for (int t = 0; t < kThreads; ++t) {
    publishers.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        preference_t m = Preference(1);
        m.header.seq = t * kPerThread + i;
        transport_.Publish(channels::kPreference, m);
      }
    });
  }
  for (std::thread& p : publishers) p.join();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (calls < kThreads * kPerThread && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  transport_.Stop();
  EXPECT_FALSE(transport_.running());
  EXPECT_EQ(calls.load(), kThreads * kPerThread);
  const int64_t n = kThreads * kPerThread;
  EXPECT_EQ(sum.load(), n * (n - 1) / 2);  // each message exactly once
  EXPECT_TRUE(errors_.empty());
}

TEST_F(TransportTest, UnsubscribeFromAnotherThreadWaitsForTheRunningHandler) {
  std::atomic<bool> in_handler{false};
  std::atomic<bool> release{false};
  std::atomic<bool> finished{false};
  const SubscriptionId id = transport_.Subscribe("CRED_SLOW", [&](const RawView&) {
    in_handler = true;
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    finished = true;
  });
  transport_.Start();
  const char byte = 'x';
  transport_.Publish("CRED_SLOW", &byte, 1);
  while (!in_handler) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::thread releaser([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    release = true;
  });
  transport_.Unsubscribe(id);
  EXPECT_TRUE(finished.load());  // Unsubscribe returned only after the call ended
  releaser.join();
  transport_.Stop();
}

TEST(LcmTransportTest, BadUrlIsAClearError) {
  try {
    LcmTransport transport("nosuchprovider://here");
    FAIL() << "expected TransportError";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchprovider://here"), std::string::npos);
  }
  EXPECT_THROW(LcmTransport(""), InvalidArgument);
}

}  // namespace
}  // namespace cred
