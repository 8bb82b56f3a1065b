#pragma once
/// @file
/// ConfigNode: one value of a scenario file (a map, a list or a scalar) with
/// its location and key path, read into checked numbers, vectors and matrices.
/// It is what the builders of the type registries (io/registry.hpp) read: a
/// controller, reference or disturbance type is added to scenario files
/// without seeing the YAML parser (this header does not include yaml-cpp).
///
/// Every error thrown here is a one-line usage Error
///     FILE:LINE:COL: key.path: what is wrong (what was expected)
/// where the location is the node's (1-based) line and column in the file,
/// `--set PATH` for a value that came from a command-line override, or FILE
/// alone for a key the file does not give.
///
/// A ConfigNode is cheap to copy (it shares the parsed tree, which it never
/// changes) and is made by the scenario loader; reading a key that is absent
/// gives an absent node (defined() is false), never an error by itself.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "contrail/core/types.hpp"

namespace contrail {

struct ConfigNodeAccess;

class ConfigNode {
 public:
  /// The integers that integer() reads exactly (through a double): [-kMaxInteger, kMaxInteger].
  static constexpr long kMaxInteger = 1'000'000'000'000'000;

  ConfigNode(const ConfigNode&) = default;
  ConfigNode(ConfigNode&&) noexcept = default;
  ConfigNode& operator=(const ConfigNode&) = default;
  ConfigNode& operator=(ConfigNode&&) noexcept = default;
  ~ConfigNode();

  /// The key path of this node in messages and in --set, e.g. "controllers.cbr.J"
  /// or "reference.q[1]".
  const std::string& path() const;
  /// "FILE:LINE:COL" of this node, "--set P" when its path is (inside) an
  /// overridden path P, or "FILE" when the file does not give it.
  std::string location() const;

  /// False for a key the file does not give.
  bool defined() const;
  bool is_null() const;    ///< given without a value (`key:` or `~`)
  bool is_scalar() const;  ///< a number, word or string
  bool is_list() const;
  bool is_map() const;
  /// The number of entries of a list or map (0 otherwise).
  std::size_t size() const;
  /// A scalar's text as written ("" for anything else).
  std::string scalar() const;

  /// Whether this map has `key`.
  bool has(const std::string& key) const;
  /// map[key], with path "PATH.key"; an absent node when the key is not given.
  ConfigNode child(const std::string& key) const;
  /// child(key) when the key is given, else this node under child(key)'s path:
  /// for a message about a key that the file omits, located at its map.
  ConfigNode child_or_self(const std::string& key) const;
  /// Entry i of a list, with path "PATH[i]"; an absent node past the end.
  ConfigNode entry(std::size_t i) const;
  /// The same node under another key path (its location is kept), e.g. for
  /// a message naming a key of the file that a computation reported.
  ConfigNode with_path(std::string path) const;
  /// The keys of a map, in file order.
  std::vector<std::string> keys() const;

  /// Requires a map (given, and a map).
  void require_map() const;
  /// Requires a map whose keys are all in `allowed`; an unknown key is
  /// reported at its own line, with a "did you mean" suggestion for a near miss.
  void check_keys(const std::vector<std::string>& allowed) const;

  /// A finite number.
  double number() const;
  /// child(key) as a finite number, or `fallback` when the key is absent.
  double number_or(const std::string& key, double fallback) const;
  /// An integer in [lo, hi]; anything else (a fraction, a number out of range)
  /// fails with "is X (expected an integer in [lo, hi])".
  long integer(long lo = -kMaxInteger, long hi = kMaxInteger) const;
  /// child(key) as an integer in [lo, hi], or `fallback` when the key is absent.
  long integer_or(const std::string& key, long fallback, long lo = -kMaxInteger, long hi = kMaxInteger) const;
  /// A scalar as a string.
  std::string string() const;
  /// child(key) as a string, or `fallback` when the key is absent.
  std::string string_or(const std::string& key, const std::string& fallback) const;
  /// A list of `n` numbers (n < 0: any length). With `broadcast`, a single
  /// number stands for n equal entries.
  Vec vector(int n, bool broadcast = false) const;
  /// A list of `n` strings (n < 0: any length).
  std::vector<std::string> strings(int n) const;
  /// An n x n matrix given as a scalar s (s I), a list of n numbers (diagonal)
  /// or a list of n lists of n numbers (full matrix).
  Mat matrix(int n) const;
  /// child(key) as a matrix, or fallback * I when the key is absent.
  Mat matrix_or(const std::string& key, int n, double fallback) const;
  /// child(key) as a symmetric positive definite matrix (fallback * I when
  /// absent, which must be SPD too), the failure located at the key.
  Mat spd_matrix_or(const std::string& key, int n, double fallback) const;

  /// Throws Error(kUsage, "LOCATION: PATH: what").
  [[noreturn]] void fail(const std::string& what) const;
  /// Runs f(); a usage Error it throws (e.g. "J: is not positive definite ...")
  /// is re-thrown with this node's location and full key path in front (a
  /// leading "key: " naming the end of the path is dropped). Other errors pass.
  void wrap(const std::function<void()>& f) const;

 private:
  friend struct ConfigNodeAccess;
  struct Impl;
  explicit ConfigNode(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

}  // namespace contrail
