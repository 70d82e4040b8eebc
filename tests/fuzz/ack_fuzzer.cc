// CRED_ACK as the designer receives it (services/designer/designer.cc OnAck).
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  ack_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  CheckSender(m.header, channels::kAck);
  fuzz::SessionValidator().Check(m);
  return 0;
}
