// The signed trailer (services/wire/message_authenticator.h) as every
// receiver's transport checks it before decoding: bytes from anyone without
// the key must never verify, whatever trailer they carry. And what this key
// seals opens exactly once, to its message.

#include <spdlog/spdlog.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "services/wire/channels.h"
#include "services/wire/message_authenticator.h"

namespace {

cred::MessageAuthenticator& Authenticator() {
  static cred::MessageAuthenticator authenticator([] {
    cred::MessageAuthenticator::Key key;
    for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(0xC0 + i);
    return key;
  }());
  return authenticator;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  cred::MessageAuthenticator& authenticator = Authenticator();
  std::string reason;
  if (authenticator.Open(cred::channels::kQuery, data, size, &reason)) __builtin_trap();

  const std::vector<uint8_t> sealed = authenticator.Seal(cred::channels::kQuery, data, size);
  if (authenticator.Open(cred::channels::kQuery, sealed.data(), sealed.size(), &reason) != size) {
    __builtin_trap();
  }
  // A replay, and the same bytes on another channel, are refused.
  if (authenticator.Open(cred::channels::kQuery, sealed.data(), sealed.size(), &reason) ||
      authenticator.Open(cred::channels::kPreference, sealed.data(), sealed.size(), &reason)) {
    __builtin_trap();
  }
  return 0;
}
