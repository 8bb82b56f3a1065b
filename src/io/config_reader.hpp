#pragma once
/// @file
/// Location-aware reading of scenario YAML nodes, and the registry of
/// controller types that the scenario loader builds from a `controllers` entry.
///
/// This header includes yaml-cpp and is internal to the app layer (src/io/, not
/// installed): it is meant for library sources (src/...) that add controller
/// types; applications use scenario.hpp, which is YAML-free.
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

#include "contrail/controllers/controller.hpp"
#include "contrail/core/types.hpp"
#include "contrail/models/plant.hpp"
#include "contrail/models/uncertainty.hpp"
#include "contrail/simulation/simulate.hpp"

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
  static constexpr long kMaxInteger = 1'000'000'000'000'000;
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

/// What a controller builder may use besides its YAML node.
struct ControllerBuildContext {
  std::shared_ptr<const Plant> nominal;  ///< the nominal model (4) with R
  std::shared_ptr<const Model> model;    ///< its structure
  /// Declared uncertainty set (may be empty). The pointers are valid during the builder call only.
  const std::vector<ParameterRange>* uncertainty;
  const SimulationOptions* simulation;  ///< the scenario's simulation settings
  const ConfigReader* reader;           ///< for located errors
  std::string path;                     ///< key path of the entry, "controllers.NAME"
};

/// Builds a controller from its `controllers` entry (keys already checked
/// against the registered list). Throws usage Errors through ctx.reader.
using ControllerBuilder =
    std::function<std::shared_ptr<const Controller>(const YAML::Node& node, const ControllerBuildContext& ctx)>;

/// Registers (or replaces) controller type `type`. `allowed_keys` are the
/// keys an entry of this type may have besides `name` and `type`.
/// Thread-safe; call it before loading scenarios (see builtin registration in
/// src/io/config_reader.cpp, register_builtin_controller_types()).
void register_controller_type(std::string type, ControllerBuilder builder, std::vector<std::string> allowed_keys);
/// Registered type names, sorted.
std::vector<std::string> registered_controller_types();
/// The keys an entry of controller type `type` may have besides `name` and
/// `type` (empty for an unknown type).
std::vector<std::string> registered_controller_keys(const std::string& type);
/// Builds the controller of one `controllers` entry: checks the keys against
/// the type's list and calls its builder. Throws a located usage Error for an
/// unknown type.
std::shared_ptr<const Controller> build_controller(const std::string& type, const YAML::Node& node,
                                                   const ControllerBuildContext& ctx);

}  // namespace contrail
