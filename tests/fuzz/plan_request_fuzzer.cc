// CRED_PLAN_REQUEST as a planner worker receives it (Execute): checks, then
// the conversion to the core's PlanJob.
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  plan_request_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  if (!CheckSender(m.header, channels::kPlanRequest).empty()) return 0;
  if (!fuzz::SessionValidator().Check(m).empty()) return 0;
  try {
    FromMessage(m);
  } catch (const std::exception&) {
  }
  return 0;
}
