// Status and Result: the tier for expected failures (missing file, bad YAML, infeasible request).
// Misuse of the API throws; internal invariants abort through OPO_CHECK.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace opo {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // bad flag, bad config value: a usage / config error (exit 2)
  kNotFound,         // a file or an id that does not exist
  kParseError,       // malformed file content (file and line in the message)
  kIoError,          // reading or writing failed
  kInfeasible,       // a well-formed request that cannot be satisfied (exit 1)
  kInternal,         // processing failed for another reason (exit 1)
};

const char* status_code_name(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status ok() { return Status(); }
  static Status invalid_argument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
  static Status not_found(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
  static Status parse_error(std::string m) { return {StatusCode::kParseError, std::move(m)}; }
  static Status io_error(std::string m) { return {StatusCode::kIoError, std::move(m)}; }
  static Status infeasible(std::string m) { return {StatusCode::kInfeasible, std::move(m)}; }
  static Status internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }

  bool is_ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "parse_error: robot.yaml:12:5: arm.dh[2].a: expected a number"
  std::string to_string() const;
  // True for errors a user fixes by changing flags or config files (exit code 2).
  bool is_usage_error() const {
    return code_ == StatusCode::kInvalidArgument || code_ == StatusCode::kParseError ||
           code_ == StatusCode::kNotFound;
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT
    if (status_.is_ok()) throw std::logic_error("Result constructed from an ok Status without value");
  }

  bool is_ok() const { return value_.has_value(); }
  explicit operator bool() const { return is_ok(); }
  const Status& status() const { return status_; }

  const T& value() const& {
    if (!value_) throw std::logic_error("Result::value() on error: " + status_.to_string());
    return *value_;
  }
  T& value() & {
    if (!value_) throw std::logic_error("Result::value() on error: " + status_.to_string());
    return *value_;
  }
  T&& value() && {
    if (!value_) throw std::logic_error("Result::value() on error: " + status_.to_string());
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }

 private:
  std::optional<T> value_;
  Status status_;
};

[[noreturn]] void check_failed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace opo

// Internal invariant: aborts with the expression and location. Not for user input.
#define OPO_CHECK(expr, msg)                                            \
  do {                                                                  \
    if (!(expr)) ::opo::check_failed(#expr, __FILE__, __LINE__, (msg)); \
  } while (0)
