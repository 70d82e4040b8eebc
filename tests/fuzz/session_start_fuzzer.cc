// CRED_SESSION_START as the belief sampler and the preference collector
// receive it (OnSessionStart): the default validator, then the session
// config parsed from config_json and the ground truth w.
#include "tests/fuzz/message_fuzzer.h"

#include <nlohmann/json.hpp>

#include "common/session_config.h"
#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  session_start_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  if (!CheckSender(m.header, channels::kSessionStart).empty()) return 0;
  fuzz::SessionValidator().Check(m);
  if (!MessageValidator().Check(m).empty()) return 0;
  try {
    const SessionConfig config = SessionConfig::FromJson(nlohmann::json::parse(m.config_json));
    ToEigen(m.true_w);
    config.ToJson();
  } catch (const std::exception&) {
  }
  return 0;
}
