#pragma once
// Loud precondition checks at public entry points. Bad input throws
// cred::InvalidArgument with a message that says what was wrong and where;
// nothing in cred aborts the process on bad input.

#include <Eigen/Core>
#include <sstream>
#include <stdexcept>
#include <string>

namespace cred {

class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace internal {
[[noreturn]] void ThrowInvalidArgument(const char* where, const std::string& what);
}  // namespace internal

// CRED_CHECK_ARG(cond, "message " << value): throws InvalidArgument naming the
// calling function when cond is false.
#define CRED_CHECK_ARG(cond, stream_expr)                                  \
  do {                                                                     \
    if (!(cond)) {                                                         \
      std::ostringstream cred_check_os_;                                   \
      cred_check_os_ << stream_expr;                                       \
      ::cred::internal::ThrowInvalidArgument(__func__, cred_check_os_.str()); \
    }                                                                      \
  } while (false)

template <typename Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& m) {
  return m.allFinite();
}

}  // namespace cred
