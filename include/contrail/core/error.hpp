#pragma once
/// @file
/// Error reporting. Every user-facing failure is an Error with a category that
/// maps to a documented process exit code (see README, "Exit codes").

#include <stdexcept>
#include <string>

namespace contrail {

/// Category of a failure, each with its own exit code.
enum class ErrorKind {
  kUsage = 2,      ///< bad input: scenario file, command line, parameter values
  kNumerical = 3,  ///< a run diverged or a numerical procedure failed
  kIo = 4,         ///< a file could not be read or written
  kInternal = 1,   ///< a bug: an invariant that should hold did not
};

/// Exception carrying a one-line, user-facing message ("where: what (expected)").
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  int exit_code() const { return static_cast<int>(kind_); }

 private:
  ErrorKind kind_;
};

/// Throws Error(kUsage, message). For invalid user input.
[[noreturn]] inline void throw_usage(const std::string& message) { throw Error(ErrorKind::kUsage, message); }

}  // namespace contrail
