// CRED_SESSION_END as the sampler, the collector and the recorder receive it.
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  session_end_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  CheckSender(m.header, channels::kSessionEnd);
  fuzz::SessionValidator().Check(m);
  return 0;
}
