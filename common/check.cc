#include "common/check.h"

namespace cred::internal {

void ThrowInvalidArgument(const char* where, const std::string& what) {
  throw InvalidArgument(std::string(where) + ": " + what);
}

}  // namespace cred::internal
