#include "turnstyle/base/status.h"

#include "turnstyle/base/limits.h"

namespace turnstyle {

const char* error_code_name(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::kOk: return "ok";
    case ErrorCode::kInvalidArgument: return "invalid_argument";
    case ErrorCode::kParseError: return "parse_error";
    case ErrorCode::kUnsupported: return "unsupported";
    case ErrorCode::kLimitExceeded: return "limit_exceeded";
    case ErrorCode::kIoError: return "io_error";
    case ErrorCode::kNotFound: return "not_found";
    case ErrorCode::kDegenerateInput: return "degenerate_input";
    case ErrorCode::kNumericalFailure: return "numerical_failure";
    case ErrorCode::kNotConverged: return "not_converged";
    case ErrorCode::kTimeout: return "timeout";
    case ErrorCode::kDeviceError: return "device_error";
    case ErrorCode::kCorrupted: return "corrupted";
    case ErrorCode::kInternal: return "internal";
  }
  return "unknown";
}

std::string Status::to_string() const {
  if (ok()) return "ok";
  return std::string(error_code_name(code_)) + ": " + message_;
}

Status Status::with_context(const std::string& context) const {
  if (ok()) return *this;
  return Status(code_, context + ": " + message_);
}

Status check_limit(const char* what, std::uint64_t value, std::uint64_t limit) {
  if (value <= limit) return Status();
  return Status(ErrorCode::kLimitExceeded, std::string(what) + " " + std::to_string(value) +
                                               " exceeds the limit of " + std::to_string(limit));
}

}  // namespace turnstyle
