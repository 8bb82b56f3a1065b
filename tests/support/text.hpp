#pragma once
// Shared test helper for located error messages.
#include <algorithm>
#include <string>

namespace contrail::testing {

/// "LINE:COL" (1-based) of the character `offset` past the first `find` in `text`.
inline std::string line_col(const std::string& text, const std::string& find, std::size_t offset = 0) {
  const std::size_t at = text.find(find) + offset;
  const std::size_t bol = text.rfind('\n', at == 0 ? 0 : at - 1);
  const std::size_t start = bol == std::string::npos || at == 0 ? 0 : bol + 1;
  return std::to_string(1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n')) + ":" +
         std::to_string(at - start + 1);
}

}  // namespace contrail::testing
