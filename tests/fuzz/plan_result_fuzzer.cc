// CRED_PLAN_RESULT as the designer's remote planning backend receives it:
// checks, then every trajectory converted to the core's Trajectory.
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  plan_result_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  CheckSender(m.header, channels::kPlanResult);
  if (!fuzz::SessionValidator().Check(m).empty()) return 0;
  try {
    for (const trajectory_t& t : m.trajectories) FromMessage(t);
  } catch (const std::exception&) {
  }
  return 0;
}
