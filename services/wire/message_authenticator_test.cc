#include "services/wire/message_authenticator.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <string>
#include <vector>

#include "common/check.h"
#include "common/testing/temp_dir.h"

namespace cred {
namespace {

MessageAuthenticator::Key KeyOf(uint8_t fill) {
  MessageAuthenticator::Key key;
  key.fill(fill);
  return key;
}

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

TEST(MessageAuthenticatorTest, SignedMessagesOpenToTheirBytes) {
  MessageAuthenticator sender(KeyOf(7)), receiver(KeyOf(7));
  const std::vector<uint8_t> message = Bytes("an LCM message");
  const std::vector<uint8_t> sealed = sender.Seal("CRED_QUERY", message.data(), message.size());
  ASSERT_EQ(sealed.size(), message.size() + MessageAuthenticator::kTrailerBytes);
  std::string reason;
  const auto body = receiver.Open("CRED_QUERY", sealed.data(), sealed.size(), &reason);
  ASSERT_TRUE(body.has_value()) << reason;
  EXPECT_EQ(*body, message.size());
  EXPECT_EQ(receiver.stats().accepted, 1);
}

TEST(MessageAuthenticatorTest, UnsignedAlteredWrongKeyAndOtherChannelAreDropped) {
  MessageAuthenticator sender(KeyOf(7)), receiver(KeyOf(7)), stranger(KeyOf(8));
  const std::vector<uint8_t> message = Bytes("answer: A");
  std::string reason;
  EXPECT_FALSE(receiver.Open("CRED_PREFERENCE", message.data(), message.size(), &reason));
  EXPECT_EQ(reason, "not signed with a session key");

  std::vector<uint8_t> altered = sender.Seal("CRED_PREFERENCE", message.data(), message.size());
  altered[8] ^= 1;  // 'A' becomes something else
  EXPECT_FALSE(receiver.Open("CRED_PREFERENCE", altered.data(), altered.size(), &reason));
  EXPECT_NE(reason.find("wrong signature"), std::string::npos);

  const auto forged = stranger.Seal("CRED_PREFERENCE", message.data(), message.size());
  EXPECT_FALSE(receiver.Open("CRED_PREFERENCE", forged.data(), forged.size(), &reason));

  const auto elsewhere = sender.Seal("CRED_ROUND", message.data(), message.size());
  EXPECT_FALSE(receiver.Open("CRED_PREFERENCE", elsewhere.data(), elsewhere.size(), &reason));
  const auto stats = receiver.stats();
  EXPECT_EQ(stats.unsigned_messages, 1);
  EXPECT_EQ(stats.bad_mac, 3);
  EXPECT_EQ(stats.accepted, 0);
}

TEST(MessageAuthenticatorTest, ReplaysAreDroppedReorderingWithinTheWindowIsNot) {
  MessageAuthenticator sender(KeyOf(1)), receiver(KeyOf(1));
  const std::vector<uint8_t> m = Bytes("m");
  std::vector<std::vector<uint8_t>> sealed;
  for (int i = 0; i < 1100; ++i) sealed.push_back(sender.Seal("C", m.data(), m.size()));
  std::string reason;
  // Out of order but new: accepted.
  EXPECT_TRUE(receiver.Open("C", sealed[5].data(), sealed[5].size(), &reason));
  EXPECT_TRUE(receiver.Open("C", sealed[3].data(), sealed[3].size(), &reason));
  // The same message again: a replay.
  EXPECT_FALSE(receiver.Open("C", sealed[3].data(), sealed[3].size(), &reason));
  EXPECT_EQ(reason, "a replay of a message already heard");
  // Far ahead, then one older than the window.
  EXPECT_TRUE(receiver.Open("C", sealed[1099].data(), sealed[1099].size(), &reason));
  EXPECT_FALSE(receiver.Open("C", sealed[4].data(), sealed[4].size(), &reason));
  EXPECT_EQ(reason, "too old (a replay?)");
  EXPECT_EQ(receiver.stats().replayed, 2);
}

TEST(MessageAuthenticatorTest, KeyFilesMustBePrivateAndLongEnough) {
  const testing::TempDir dir("cred_key_test");
  const std::string path = dir.File("session.key");
  MessageAuthenticator::WriteKeyFile(path);
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const auto key = MessageAuthenticator::ReadKeyFile(path);
  EXPECT_EQ(MessageAuthenticator::ReadKeyFile(path), key);
  ::chmod(path.c_str(), 0644);
  EXPECT_THROW(MessageAuthenticator::ReadKeyFile(path), InvalidArgument);
  EXPECT_THROW(MessageAuthenticator::ReadKeyFile(dir.File("missing.key")), InvalidArgument);
}

}  // namespace
}  // namespace cred
