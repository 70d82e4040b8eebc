// CRED_HISTORY as the belief sampler receives it (OnHistory): checks, then
// each round's answer and features converted to the core's Preference.
#include "tests/fuzz/message_fuzzer.h"

#include "common/likelihood.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  history_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  if (!CheckSender(m.header, channels::kHistory).empty()) return 0;
  if (!fuzz::SessionValidator().Check(m).empty()) return 0;
  try {
    for (int i = 0; i < m.num_rounds; ++i) {
      Preference p;
      p.answer = AnswerFromCode(m.answers[i]);
      p.phi_a = ToEigen(m.features_a[i]);
      p.phi_b = ToEigen(m.features_b[i]);
    }
  } catch (const std::exception&) {
  }
  return 0;
}
