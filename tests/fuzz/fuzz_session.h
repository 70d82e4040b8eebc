#pragma once
// The session the message harnesses' validator is set up for; the seeds of
// fuzz_seeds.cc belong to it, so mutations reach past the session and
// dimension checks.

#include "services/wire/message_validator.h"

namespace cred::fuzz {

inline constexpr char kSessionId[] = "fuzz-session";
inline constexpr int kFeatureDim = 4;
inline constexpr int kThetaDim = 6;

// A validator as a service holds it during round 1 of that session.
inline const MessageValidator& SessionValidator() {
  static const MessageValidator validator([] {
    MessageValidator::Options options;
    options.session_id = kSessionId;
    options.feature_dim = kFeatureDim;
    options.theta_dim = kThetaDim;
    options.min_round = 1;
    return options;
  }());
  return validator;
}

}  // namespace cred::fuzz
