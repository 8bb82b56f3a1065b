#pragma once
/// @file
/// Numbers as text, for messages and for every file the application writes.

#include <cstddef>
#include <string>

namespace contrail {

/// Room that format_double_to needs at `first`. The longest text is 24
/// characters ("-2.2250738585072014e-308"); the rest is scratch that it may
/// overwrite past the end of the text (fixed-size block copies, no calls).
inline constexpr std::size_t kMaxDoubleChars = 48;

/// Shortest decimal text that reads back to exactly `v` ("nan", "inf", "-inf"
/// for non-finite), so that outputs are deterministic and lossless. Finite
/// values read exactly as `std::to_chars(first, last, v)` writes them: the
/// shortest digits, the nearest of those to `v`, fixed or scientific notation,
/// whichever is shorter.
std::string format_double(double v);

/// Writes format_double(v) at `first` (room for kMaxDoubleChars characters) and
/// returns the end of the text. No allocation; the CSV writers format hundreds of
/// thousands of numbers per run with it.
char* format_double_to(char* first, double v);

/// Appends format_double(v) to `out` without a temporary string.
void append_double(std::string& out, double v);

}  // namespace contrail
