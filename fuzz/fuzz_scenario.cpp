/// @file
/// libFuzzer target for the scenario loader (contrail::load_scenario_string).
///
/// The input is YAML text. Lines of the form `#set KEY.PATH=VALUE` (YAML
/// comments, so they never change how the text parses) are also applied as
/// --set overrides in a second load, up to kMaxOverrides of them, and a
/// scenario that loads with overrides is reloaded from its re-emitted YAML
/// (Scenario::yaml), which exercises the emitter round trip.
///
/// Lines of the form `#expr SOURCE` give expressions in t and x to the
/// expression parser directly (contrail/expr/expression.hpp), up to
/// kMaxExpressions of them: a source it accepts is evaluated at a few points
/// and enclosed over a box (when it has an interval extension). Not checked
/// here: that the values lie in the enclosure, which holds only where every
/// subexpression is in its domain (min(2, sqrt(t)) is 2 at t = -1, where the
/// enclosure covers sqrt's defined part); tests/io/test_expression.cpp checks
/// it on sources that stay in theirs.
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
#include "contrail/expr/expression.hpp"
#include "contrail/io/scenario.hpp"

namespace {

constexpr std::size_t kMaxOverrides = 4;
constexpr std::size_t kMaxExpressions = 4;
constexpr std::string_view kSetPrefix = "#set ";
constexpr std::string_view kExprPrefix = "#expr ";

/// The text after `prefix` on the lines that start with it, at most `max` of them.
std::vector<std::string> lines_with(const std::string& text, std::string_view prefix, std::size_t max) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < text.size() && out.size() < max) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    if (line.substr(0, prefix.size()) == prefix) out.emplace_back(line.substr(prefix.size()));
    pos = end + 1;
  }
  return out;
}

/// Parses `source`; when accepted, evaluates it at three points of a box and encloses it over the box.
void check_expression(const std::string& source) {
  try {
    const contrail::Expression e(source, {"t", "x"}, "fuzz");
    const contrail::Interval box[2] = {{-0.5, 1.25}, {0.75, 2.0}};
    contrail::Interval r;
    volatile bool enclosed = e.enclose(box, &r);
    (void)enclosed;
    for (const double u : {0.0, 0.3, 1.0}) {
      const double point[2] = {box[0].lo + u * (box[0].hi - box[0].lo), box[1].hi - u * (box[1].hi - box[1].lo)};
      volatile double v = e.eval(point);
      (void)v;
    }
  } catch (const contrail::Error&) {
    // the documented way to refuse a source
  }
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
  for (const auto& source : lines_with(yaml, kExprPrefix, kMaxExpressions)) check_expression(source);
  const auto overrides = lines_with(yaml, kSetPrefix, kMaxOverrides);
  if (!overrides.empty()) {
    std::string effective;
    if (load(yaml, overrides, &effective)) load(effective, {}, nullptr);
  }
  return 0;
}
