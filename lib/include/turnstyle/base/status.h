// Status and Result<T>: the error values every public entry point returns.
// Modelled on Draco's Status/StatusOr: no exception leaves the public API; a failure is a
// code plus a message that names the problem.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace turnstyle {

/// Error classes. Stable numeric values: the C API maps them to negative integers.
enum class ErrorCode : int {
  kOk = 0,
  kInvalidArgument = 1,   ///< a caller passed a bad value (k >= n, empty path, ...)
  kParseError = 2,        ///< input bytes are malformed
  kUnsupported = 3,       ///< well-formed but not something we handle (point cloud, ...)
  kLimitExceeded = 4,     ///< a declared or actual size exceeds Limits
  kIoError = 5,           ///< file system or pipe failure
  kNotFound = 6,          ///< a file, device or label does not exist
  kDegenerateInput = 7,   ///< geometry cannot be processed (empty, all faces degenerate, NaN)
  kNumericalFailure = 8,  ///< factorization or solver breakdown
  kNotConverged = 9,      ///< iterative method stopped before its tolerance
  kTimeout = 10,          ///< a deadline passed
  kDeviceError = 11,      ///< USB / transport failure (unplugged, stalled)
  kCorrupted = 12,        ///< checksum or integrity check failed
  kInternal = 13,         ///< a bug: an invariant of ours did not hold
};

/// Short stable name of a code, e.g. "parse_error".
const char* error_code_name(ErrorCode code) noexcept;

/// A code and a message; default-constructed Status is OK.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}

  bool ok() const noexcept { return code_ == ErrorCode::kOk; }
  ErrorCode code() const noexcept { return code_; }
  const std::string& message() const noexcept { return message_; }
  /// "parse_error: <message>" (or "ok").
  std::string to_string() const;

  /// Returns a copy whose message is prefixed with `context: `.
  Status with_context(const std::string& context) const;

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

inline Status ok_status() { return Status(); }

/// Either a value or a non-OK Status.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : data_(std::in_place_index<1>, std::move(value)) {}  // NOLINT: implicit on purpose
  Result(Status status) : data_(std::in_place_index<0>, std::move(status)) {  // NOLINT
    assert(!std::get<0>(data_).ok() && "Result constructed from an OK status");
    if (std::get<0>(data_).ok()) {
      std::get<0>(data_) = Status(ErrorCode::kInternal, "Result built from an OK status");
    }
  }

  bool ok() const noexcept { return data_.index() == 1; }
  explicit operator bool() const noexcept { return ok(); }

  /// The error; OK when a value is held.
  Status status() const { return ok() ? Status() : std::get<0>(data_); }

  T& value() & { return std::get<1>(data_); }
  const T& value() const& { return std::get<1>(data_); }
  T&& value() && { return std::get<1>(std::move(data_)); }

  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<Status, T> data_;
};

}  // namespace turnstyle

#define TS_CONCAT_INNER_(a, b) a##b
#define TS_CONCAT_(a, b) TS_CONCAT_INNER_(a, b)

/// Returns the Status of `expr` from the enclosing function when it is not OK.
#define TS_RETURN_IF_ERROR(expr)                          \
  do {                                                    \
    ::turnstyle::Status ts_status_ = (expr);              \
    if (!ts_status_.ok()) return ts_status_;              \
  } while (false)

#define TS_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()

/// `TS_ASSIGN_OR_RETURN(auto x, f());` binds the value or returns the error.
#define TS_ASSIGN_OR_RETURN(lhs, expr) \
  TS_ASSIGN_OR_RETURN_IMPL_(TS_CONCAT_(ts_result_, __LINE__), lhs, expr)
