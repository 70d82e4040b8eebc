// CRED_ROUND as the recorder receives it: checks, then the vectors its round
// record is made of.
#include "tests/fuzz/message_fuzzer.h"

#include "services/wire/channels.h"
#include "services/wire/round_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cred;
  round_t m{};
  if (!fuzz::Decode(data, size, &m)) return 0;
  CheckShape(m);
  if (!CheckSender(m.header, channels::kRound).empty()) return 0;
  if (!fuzz::SessionValidator().Check(m).empty()) return 0;
  const Eigen::VectorXd theta = ToEigen(m.theta);
  const Eigen::VectorXd a = ToEigen(m.features_a);
  const Eigen::VectorXd b = ToEigen(m.features_b);
  const Eigen::VectorXd mean = ToEigen(m.belief_mean);
  // The recorder compares the round's features with its query's.
  if (a.size() != b.size() || mean.size() != a.size()) __builtin_trap();
  return 0;
}
