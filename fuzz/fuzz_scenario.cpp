/// @file
/// libFuzzer target for the scenario loader (contrail::load_scenario_string).
///
/// The input is YAML text. Lines of the form `#set KEY.PATH=VALUE` (YAML
/// comments, so they never change how the text parses) are also applied as
/// --set overrides in a second load, up to kMaxOverrides of them, and a
/// scenario that loads with overrides is reloaded from its re-emitted YAML
/// (Scenario::yaml), which exercises the emitter round trip.
///
/// The loader's contract is that any bad input throws contrail::Error. Only
/// that is caught here: any other exception escaping (YAML::Exception,
/// std::out_of_range, ...) terminates the process and is a finding, like a
/// crash, a leak, a timeout or a sanitizer report.
///
/// Build: scripts/fuzz.sh (clang, -DCONTRAIL_FUZZ=ON).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "contrail/core/error.hpp"
#include "contrail/io/scenario.hpp"

namespace {

constexpr std::size_t kMaxOverrides = 4;
constexpr std::string_view kSetPrefix = "#set ";

std::vector<std::string> overrides_in(const std::string& text) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < text.size() && out.size() < kMaxOverrides) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    if (line.substr(0, kSetPrefix.size()) == kSetPrefix) out.emplace_back(line.substr(kSetPrefix.size()));
    pos = end + 1;
  }
  return out;
}

/// True if the load succeeded; false if it threw contrail::Error.
bool load(const std::string& yaml, const std::vector<std::string>& overrides, std::string* effective) {
  try {
    const contrail::Scenario s = contrail::load_scenario_string(yaml, "fuzz.yaml", overrides);
    if (effective) *effective = s.yaml;
    return true;
  } catch (const contrail::Error&) {
    return false;  // the documented way to reject input
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  load(yaml, {}, nullptr);
  const auto overrides = overrides_in(yaml);
  if (!overrides.empty()) {
    std::string effective;
    if (load(yaml, overrides, &effective)) load(effective, {}, nullptr);
  }
  return 0;
}
