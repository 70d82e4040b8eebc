// CRED_QUERY as the belief sampler and the preference collector receive it
// (checks, then the conversion to the core's Query) and as the recorder
// stores it (each trajectory converted on its own).
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  query_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  if (!CheckSender(m.header, channels::kQuery).empty()) return 0;
  if (!fuzz::SessionValidator().Check(m).empty()) return 0;
  FromMessage(m.a);  // the validator checked both shapes: cannot throw
  FromMessage(m.b);
  try {
    FromMessage(m, fuzz::kFeatureDim);
  } catch (const std::exception&) {
  }
  return 0;
}
