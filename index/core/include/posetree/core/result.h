// Errors the user can cause come back as values: Result<T> holds a T or an Error.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace posetree {

// What went wrong, in words that name the file, line or field.
struct Error {
  std::string message;
  int code = 0;  // a category where callers must tell errors apart (e.g. IndexErrorCode)
};

// A value or the Error that prevented it; check ok() before value().
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}
  Result(Error error) : state_(std::move(error)) {}

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { return std::get<0>(state_); }
  const T& value() const& { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  const Error& error() const { return std::get<1>(state_); }

 private:
  std::variant<T, Error> state_;
};

// The Result of an operation that yields nothing but may fail.
struct Ok {};
using Status = Result<Ok>;

}  // namespace posetree
