#pragma once
/// @file
/// Scenarios: everything one `contrail run` needs (nominal model, true plant,
/// uncertainty set, reference, initial state, simulation and metric settings,
/// controllers), loaded from YAML. The format is documented in
/// docs/scenario-format.md; the built-in default is the paper's example
/// (examples/paper_cart_pendulum.yaml, embedded at build time).

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "contrail/studies/certify.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

/// Default of `simulation.max_output_bytes`: the most one command (run,
/// montecarlo, certify) may write, 2 GiB.
inline constexpr double kDefaultMaxOutputBytes = 2147483648.0;

/// A loaded, validated scenario: the Problem the studies take
/// (studies/problem.hpp), plus what only a file has: where it came from, its
/// text, where each key was given, the `certify` section and the output limit.
struct Scenario : Problem {
  std::string source;      ///< file name, or "<built-in>"
  std::string yaml;        ///< the effective YAML (the file text, or re-emitted after --set overrides)
  std::string model_file;  ///< model.file resolved (a URDF model), else ""

  Vec nominal_parameters;
  Mat R;

  CertifyOptions certify;  ///< the `certify` section (contrail certify)
  /// `simulation.max_output_bytes`: a command refuses to start when it would write more.
  double max_output_bytes = kDefaultMaxOutputBytes;
  /// Where some keys were given ("FILE:LINE:COL", or "--set PATH"), by key path:
  /// the simulation and certify sections and their keys, for messages that
  /// come after loading (see location()).
  std::map<std::string, std::string> locations;

  /// The location of key `path` for a message: its own when it was given, else
  /// that of its nearest given parent section, else `source`.
  std::string location(const std::string& path) const;
};

/// Loads a scenario file. `overrides` are "key.path=value" strings (the
/// command line's --set), applied to the YAML tree before validation.
/// Throws Error(kIo) if the file cannot be read, Error(kUsage) for any
/// invalid content, located "FILE:LINE:COL: key.path: what (expected)".
Scenario load_scenario_file(const std::string& path, const std::vector<std::string>& overrides = {});
/// Same from YAML text; `source_name` is used in error locations.
Scenario load_scenario_string(const std::string& yaml, const std::string& source_name,
                              const std::vector<std::string>& overrides = {});
/// The built-in default scenario (the paper's example), byte for byte the
/// file examples/paper_cart_pendulum.yaml of the source tree.
std::string default_scenario_yaml();
/// Reads a whole file; throws Error(kIo, "cannot open FILE: reason").
std::string read_text_file(const std::string& path);

}  // namespace contrail
