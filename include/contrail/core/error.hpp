#pragma once
/// @file
/// Error reporting. Every user-facing failure is an Error with a category that
/// maps to a documented process exit code (see README, "Exit codes").

#include <cmath>
#include <cstdio>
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

/// A number for a message: integers below 10^6 in full, anything else with 3
/// significant digits and a plain exponent ("10001", "0.001", "9.1e12", "1e-12").
inline std::string message_number(double v) {
  char buf[40];
  if (v > -1e6 && v < 1e6 && v == std::floor(v))
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.3g", v);
  std::string s = buf;
  const auto e = s.find('e');
  if (e == std::string::npos) return s;
  std::string exp = s.substr(e + 1);
  const bool negative = !exp.empty() && exp[0] == '-';
  if (!exp.empty() && (exp[0] == '+' || exp[0] == '-')) exp.erase(0, 1);
  while (exp.size() > 1 && exp[0] == '0') exp.erase(0, 1);
  return s.substr(0, e) + "e" + (negative ? "-" : "") + exp;
}

}  // namespace contrail
