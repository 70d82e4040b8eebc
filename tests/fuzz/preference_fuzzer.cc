// CRED_PREFERENCE as the designer and the belief sampler receive it: checks,
// then the answer code converted to the core's Answer.
#include "tests/fuzz/message_fuzzer.h"

#include "common/likelihood.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  preference_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  if (!CheckSender(m.header, channels::kPreference).empty()) return 0;
  if (!fuzz::SessionValidator().Check(m).empty()) return 0;
  try {
    AnswerFromCode(m.answer);
  } catch (const std::exception&) {
  }
  return 0;
}
