// CRED_BELIEF as the designer receives it (HandleBelief): checks, then the
// conversion to the core's Belief.
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  belief_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  if (!CheckSender(m.header, channels::kBelief).empty()) return 0;
  if (!fuzz::SessionValidator().Check(m).empty()) return 0;
  try {
    const Belief belief = FromMessage(m, fuzz::kFeatureDim);
    // What the designer does next with it: the mean is the reward estimate.
    if (belief.mean.size() != fuzz::kFeatureDim) __builtin_trap();
  } catch (const std::exception&) {
  }
  return 0;
}
