#pragma once
// Expected failures are values: Result<T> holds either a T or an Error with a message that names
// the offending value. Bugs (broken preconditions inside our own code) use BFTSMPC_CHECK instead.

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace bftsmpc {

/// An expected failure: what went wrong, in words a user can act on.
struct Error {
  std::string message;
};

/// Either a value or an Error. Thread-safety: a plain value type.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}            // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}        // NOLINT(google-explicit-constructor)

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }

  /// The value; calling it on an error is a bug and throws std::logic_error with the message.
  const T& value() const& {
    if (!ok()) throw std::logic_error("Result::value() on error: " + error().message);
    return std::get<T>(v_);
  }
  T& value() & {
    if (!ok()) throw std::logic_error("Result::value() on error: " + error().message);
    return std::get<T>(v_);
  }
  T&& value() && {
    if (!ok()) throw std::logic_error("Result::value() on error: " + error().message);
    return std::get<T>(std::move(v_));
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  /// On a temporary the value is moved out, so `for (auto& x : *make())` does not dangle.
  T operator*() && { return std::move(*this).value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  /// The error; calling it on a value is a bug.
  const Error& error() const {
    if (ok()) throw std::logic_error("Result::error() on a value");
    return std::get<Error>(v_);
  }

 private:
  std::variant<T, Error> v_;
};

/// Result for operations that return nothing on success.
struct Ok {};
using Status = Result<Ok>;

inline Error make_error(std::string message) { return Error{std::move(message)}; }

}  // namespace bftsmpc
