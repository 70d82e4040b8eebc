#include "services/wire/transport_pool.h"

#include <gtest/gtest.h>

#include <string>

#include "services/wire/channels.h"

namespace cred {
namespace {

MessageAuthenticator::Key TestKey() {
  MessageAuthenticator::Key key{};
  for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(i * 7 + 1);
  return key;
}

TEST(TransportPoolTest, TheSessionUrlIsTheSessionTransport) {
  LcmTransport session("memq://");
  TransportPool pool(session);
  EXPECT_EQ(&pool.For(""), &session);
  EXPECT_EQ(&pool.For("memq://"), &session);
  EXPECT_EQ(pool.size(), 0);
}

TEST(TransportPoolTest, OpensEachOtherUrlOnceWithTheSessionKey) {
  LcmTransport::Options options;
  options.url = "memq://";
  options.key = TestKey();
  LcmTransport session(options);
  TransportPool pool(session);
  // memq:// ignores what follows the provider: two URLs, two separate queues.
  Transport& a = pool.For("memq://a");
  Transport& b = pool.For("memq://b");
  EXPECT_NE(&a, &session);
  EXPECT_NE(&a, &b);
  EXPECT_EQ(&pool.For("memq://a"), &a);
  EXPECT_EQ(pool.size(), 2);
  EXPECT_EQ(a.url(), "memq://a");
  EXPECT_TRUE(dynamic_cast<LcmTransport&>(a).authenticated());

  // What goes out on one is heard there and not on the session transport.
  int on_a = 0, on_session = 0;
  a.Subscribe(channels::kPlanResult, [&](const RawView&) { ++on_a; });
  session.Subscribe(channels::kPlanResult, [&](const RawView&) { ++on_session; });
  const uint8_t bytes[] = {1, 2, 3};
  a.Publish(channels::kPlanResult, bytes, sizeof bytes);
  while (a.HandleOnce(0)) {
  }
  while (session.HandleOnce(0)) {
  }
  EXPECT_EQ(on_a, 1);
  EXPECT_EQ(on_session, 0);
  EXPECT_EQ(dynamic_cast<LcmTransport&>(a).authentication_stats().accepted, 1);
}

TEST(TransportPoolTest, AUrlThatCannotBeOpenedFailsEveryTimeWithItsName) {
  LcmTransport session("memq://");
  TransportPool pool(session);
  for (int i = 0; i < 2; ++i) {
    try {
      pool.For("nosuch://239.255.76.67:7668");
      FAIL() << "an unknown provider was opened";
    } catch (const TransportError& e) {
      EXPECT_NE(std::string(e.what()).find("nosuch://239.255.76.67:7668"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(pool.size(), 0);
}

}  // namespace
}  // namespace cred
