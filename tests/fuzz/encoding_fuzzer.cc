// CheckEncoding (services/wire/messages.h) against lcm-gen's decoders: for
// the CRED type whose fingerprint the input starts with, it passes exactly
// what T::decode decodes — so the transport, which decodes only what it
// passes, refuses no message the decoder would take. Inputs on which the
// decoder cannot be run (a string length below 1: it throws, or for
// INT32_MIN crashes) are only walked.

#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "services/wire/messages.h"

namespace {

template <class T>
bool Agrees(const uint8_t* data, size_t size, uint64_t fingerprint) {
  if (fingerprint != static_cast<uint64_t>(T::getHash())) return false;
  const std::string walked = cred::CheckEncoding(T::getTypeName(), data + 8, size - 8);
  if (walked.rfind("string length", 0) == 0) return true;
  T message{};
  int decoded = -1;
  try {
    decoded = message.decode(data, 0, static_cast<int>(size));
  } catch (const std::exception&) {
  }
  if (walked.empty() != (decoded >= 0)) __builtin_trap();
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  if (size < 8) return 0;
  uint64_t fingerprint = 0;
  for (int i = 0; i < 8; ++i) fingerprint = (fingerprint << 8) | data[i];
  Agrees<ack_t>(data, size, fingerprint) || Agrees<belief_t>(data, size, fingerprint) ||
      Agrees<header_t>(data, size, fingerprint) || Agrees<heartbeat_t>(data, size, fingerprint) ||
      Agrees<history_t>(data, size, fingerprint) ||
      Agrees<plan_request_t>(data, size, fingerprint) ||
      Agrees<plan_result_t>(data, size, fingerprint) ||
      Agrees<preference_t>(data, size, fingerprint) || Agrees<query_t>(data, size, fingerprint) ||
      Agrees<round_t>(data, size, fingerprint) || Agrees<session_end_t>(data, size, fingerprint) ||
      Agrees<session_start_t>(data, size, fingerprint) ||
      Agrees<trajectory_t>(data, size, fingerprint);
  return 0;
}
