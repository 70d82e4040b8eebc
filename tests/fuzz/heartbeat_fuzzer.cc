// CRED_HEARTBEAT as the designer and the recorder receive it; heartbeats are
// bound to no session, so the default validator is the one services use.
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  heartbeat_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  CheckSender(m.header, channels::kHeartbeat);
  MessageValidator().Check(m);
  fuzz::SessionValidator().Check(m);
  return 0;
}
