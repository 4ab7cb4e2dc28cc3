#pragma once
// Always-on checks for bugs (never compiled out, unlike assert). The message carries the values.

#include <sstream>
#include <stdexcept>
#include <string>

namespace bftsmpc {

/// Thrown when an internal invariant is broken: a bug in bftsmpc, never an expected failure.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace detail {
[[noreturn]] inline void check_failed(const char* cond, const char* file, int line, const std::string& msg) {
  std::ostringstream os;
  os << file << ":" << line << ": check failed: " << cond;
  if (!msg.empty()) os << " (" << msg << ")";
  throw InternalError(os.str());
}
}  // namespace detail

}  // namespace bftsmpc

/// BFTSMPC_CHECK(cond, stream-expr): e.g. BFTSMPC_CHECK(n > 0, "n=" << n).
#define BFTSMPC_CHECK(cond, ...)                                                           \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::ostringstream bftsmpc_check_os_;                                                \
      bftsmpc_check_os_ << "" __VA_OPT__(<<) __VA_ARGS__;                                  \
      ::bftsmpc::detail::check_failed(#cond, __FILE__, __LINE__, bftsmpc_check_os_.str()); \
    }                                                                                      \
  } while (false)
