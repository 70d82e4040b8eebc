#pragma once
// What the message harnesses share: the session (fuzz_session.h), decoding
// as a transport does, and silence.

#include <spdlog/spdlog.h>

#include <cstddef>
#include <cstdint>

#include "services/wire/transport.h"
#include "tests/fuzz/fuzz_session.h"

namespace cred::fuzz {

// Decodes data as a T exactly as every typed subscription does
// (DecodeMessage: type fingerprint, CheckEncoding, T::decode, no trailing
// bytes); false when the transport would drop it.
template <class T>
bool Decode(const uint8_t* data, size_t size, T* message) {
  RawView raw;
  raw.data = data;
  raw.size = size;
  return DecodeMessage(raw, message).empty();
}

}  // namespace cred::fuzz

// Rejections are the expected outcome of almost every input: not logged.
// (Each harness is one translation unit, so this is defined once.)
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}
