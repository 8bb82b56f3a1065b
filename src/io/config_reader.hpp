#pragma once
/// @file
/// Location-aware reading of scenario YAML nodes (ConfigReader), the bridge to
/// the public, YAML-free ConfigNode (contrail/io/config.hpp), and the lookups
/// of the type registries (contrail/io/registry.hpp) that the loader calls.
///
/// This header includes yaml-cpp and is internal to the app layer (src/io/, not
/// installed). Types are added through contrail/io/registry.hpp, whose
/// builders read ConfigNodes.
///
/// Every error thrown here is a one-line usage Error
///     FILE:LINE:COL: key.path: what is wrong (what was expected)
/// where the location is the YAML node's (1-based) line and column, or
/// `--set PATH` for a value that came from a command-line override.

#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "contrail/core/types.hpp"
#include "contrail/io/config.hpp"
#include "contrail/io/registry.hpp"

namespace contrail {

/// Turns YAML nodes into checked values, reporting failures with the node's
/// location and key path. Cheap to copy; holds no YAML state.
class ConfigReader {
 public:
  /// `source`: the file name printed in locations. `overrides`: key paths set
  /// on the command line (their values have no file location).
  explicit ConfigReader(std::string source, std::vector<std::string> overrides = {});

  /// "FILE:LINE:COL" for `node`, or "--set P" when `path` is (inside) an
  /// overridden path P, or "FILE" when the node has no mark.
  std::string location(const YAML::Node& node, const std::string& path) const;
  /// Throws Error(kUsage, "LOCATION: path: what").
  [[noreturn]] void fail(const YAML::Node& node, const std::string& path, const std::string& what) const;
  /// Runs f(); a usage Error it throws (e.g. "J: is not positive definite ...")
  /// is re-thrown with the location of `node` and the full key `path` in front.
  void wrap(const YAML::Node& node, const std::string& path, const std::function<void()>& f) const;

  /// Requires `node` to be a map whose keys are all in `allowed`; an unknown
  /// key is reported at its own line, with a "did you mean" suggestion for a
  /// near miss.
  void check_keys(const YAML::Node& node, const std::string& path, const std::vector<std::string>& allowed) const;
  /// Requires `node` to be present and a map.
  void require_map(const YAML::Node& node, const std::string& path) const;

  /// A finite number.
  double number(const YAML::Node& node, const std::string& path) const;
  /// map[key] as a finite number, or `fallback` when the key is absent.
  double number_or(const YAML::Node& map, const std::string& key, const std::string& path, double fallback) const;
  /// The integers that integer() reads exactly (through a double): [-kMaxInteger, kMaxInteger].
  static constexpr long kMaxInteger = ConfigNode::kMaxInteger;
  /// An integer in [lo, hi]; anything else (a fraction, a number out of range)
  /// fails with "is X (expected an integer in [lo, hi])".
  long integer(const YAML::Node& node, const std::string& path, long lo = -kMaxInteger, long hi = kMaxInteger) const;
  /// map[key] as an integer in [lo, hi], or `fallback` when the key is absent.
  long integer_or(const YAML::Node& map, const std::string& key, const std::string& path, long fallback,
                  long lo = -kMaxInteger, long hi = kMaxInteger) const;
  /// A scalar as a string.
  std::string string(const YAML::Node& node, const std::string& path) const;
  std::string string_or(const YAML::Node& map, const std::string& key, const std::string& path,
                        const std::string& fallback) const;
  /// A list of `n` numbers (n < 0: any length). With `broadcast`, a single
  /// number stands for n equal entries.
  Vec vector(const YAML::Node& node, const std::string& path, int n, bool broadcast = false) const;
  /// A list of strings (n < 0: any length).
  std::vector<std::string> strings(const YAML::Node& node, const std::string& path, int n) const;
  /// An n x n matrix given as a scalar s (s I), a list of n numbers (diagonal)
  /// or a list of n lists of n numbers (full matrix).
  Mat matrix(const YAML::Node& node, const std::string& path, int n) const;
  /// map[key] as a matrix, or fallback * I when absent.
  Mat matrix_or(const YAML::Node& map, const std::string& key, const std::string& path, int n, double fallback) const;
  /// A symmetric positive definite n x n matrix (check_spd with the location).
  Mat spd_matrix_or(const YAML::Node& map, const std::string& key, const std::string& path, int n,
                    double fallback) const;

  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::vector<std::string> overrides_;
};

/// A key that occurs twice in one YAML mapping (yaml-cpp keeps both and
/// looks up the first, so the second would be silently ignored).
struct DuplicateKey {
  std::string path;   ///< key path of the second occurrence, e.g. "simulation.horizon"
  YAML::Mark first;   ///< where the key first occurs
  YAML::Mark second;  ///< where it occurs again
};
/// The first duplicate key (in document order) of the first YAML document in
/// `text`, which must already have been parsed into `root` (YAML::Load(text)):
/// every mapping is checked, at any depth, inside lists too. Keys compare as
/// their scalar text (`a` and `"a"` are the same key); an alias key compares as
/// the scalar it names; keys that are lists or maps are not compared. The path
/// starts with `prefix` and names list entries by their `name` (a map with a
/// scalar `name`) or as `[i]`. Linear in the text: aliases are not expanded.
std::optional<DuplicateKey> find_duplicate_key(const std::string& text, const YAML::Node& root,
                                               const std::string& prefix = "");

/// Levenshtein distance (for "did you mean" suggestions).
int edit_distance(const std::string& a, const std::string& b);
/// The candidate closest to `word` when it is a near miss (distance <= 2 and
/// less than half the word's length), else "".
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);

/// Makes ConfigNodes (include/contrail/io/config.hpp), the YAML-free facade
/// that the registries' builders read.
struct ConfigNodeAccess {
  /// A node of the tree read by `reader`, under key path `path`.
  static ConfigNode make(std::shared_ptr<const ConfigReader> reader, const YAML::Node& node, std::string path);
};

// --- The registries' lookups, for the scenario loader (src/io/registry.cpp) ---------

/// Builds the controller of one `controllers` entry `node` (path ctx.path):
/// checks its keys against the type's list (plus `name` and `type`) and calls
/// its builder. Fails at `type` for an unknown type.
std::shared_ptr<const Controller> build_controller(const std::string& type, const ConfigNode& node,
                                                   const ControllerBuildContext& ctx);
/// Builds the reference of the `reference` section `node` (path ctx.path):
/// reads and looks up its `type`, checks its keys, calls the builder.
std::unique_ptr<Reference> build_reference(const ConfigNode& node, const ReferenceBuildContext& ctx);
/// Builds one disturbance entry `node` (path ctx.path) likewise; nullptr: no term.
std::unique_ptr<Disturbance> build_disturbance(const ConfigNode& node, const DisturbanceBuildContext& ctx);

}  // namespace contrail
