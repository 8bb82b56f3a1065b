#pragma once
/// @file
/// Numbers as text, for messages and for every file the application writes.

#include <string>

namespace contrail {

/// Shortest decimal text that reads back to exactly `v` ("nan", "inf", "-inf"
/// for non-finite), so that outputs are deterministic and lossless.
std::string format_double(double v);

/// Appends format_double(v) to `out` without a temporary string (the CSV
/// writers format hundreds of thousands of numbers per run).
void append_double(std::string& out, double v);

}  // namespace contrail
