#pragma once
// Integers of the JSON configs. nlohmann's get<int>() converts a float such
// as 1e70 with a static_cast (undefined behaviour: any value) and wraps an
// integer outside int's range silently; GetInteger refuses both.

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <type_traits>

#include "common/check.h"

namespace cred {

// value as an Int; throws InvalidArgument naming `key` unless value is a
// JSON integer Int can hold.
template <class Int>
Int GetInteger(const nlohmann::json& value, const char* key) {
  static_assert(std::is_integral_v<Int>, "GetInteger reads integers");
  using Limits = std::numeric_limits<Int>;
  bool fits = false;
  if (value.is_number_unsigned()) {
    fits = value.get<uint64_t>() <= static_cast<uint64_t>(Limits::max());
  } else if (value.is_number_integer()) {
    const int64_t v = value.get<int64_t>();
    fits = v >= static_cast<int64_t>(Limits::min()) &&
           (v < 0 || static_cast<uint64_t>(v) <= static_cast<uint64_t>(Limits::max()));
  }
  CRED_CHECK_ARG(fits, "'" << key << "' must be an integer in [" << +Limits::min() << ", "
                           << +Limits::max() << "], got " << value.dump());
  return value.get<Int>();
}

}  // namespace cred
