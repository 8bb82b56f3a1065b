/// @file
/// ConfigReader (located YAML reading) and the duplicate-key finder.

#include "io/config_reader.hpp"

#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>

#include "contrail/controllers/cbr.hpp"  // check_spd
#include "contrail/core/error.hpp"

namespace contrail {

namespace {

std::string node_kind(const YAML::Node& n) {
  if (!n.IsDefined()) return "nothing";  // an absent key (Type() would throw on it)
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    default:
      return "nothing";
  }
}

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

}  // namespace

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const int sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string closest_match(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  int best_d = 1 << 30;
  for (const auto& c : candidates) {
    const int d = edit_distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  const int limit = std::min<int>(2, std::max<int>(1, static_cast<int>(word.size()) / 2));
  return best_d <= limit ? best : std::string();
}

ConfigReader::ConfigReader(std::string source, std::vector<std::string> overrides)
    : source_(std::move(source)), overrides_(std::move(overrides)) {}

std::string ConfigReader::location(const YAML::Node& node, const std::string& path) const {
  // The longest overridden path that is `path` itself or one of its ancestors.
  const std::string* best = nullptr;
  for (const auto& o : overrides_) {
    if (path == o || starts_with(path, o + ".") || starts_with(path, o + "[")) {
      if (!best || o.size() > best->size()) best = &o;
    }
  }
  if (best) return "--set " + *best;
  if (node.IsDefined()) {
    const YAML::Mark m = node.Mark();
    if (m.line >= 0) return source_ + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  return source_;
}

void ConfigReader::fail(const YAML::Node& node, const std::string& path, const std::string& what) const {
  throw Error(ErrorKind::kUsage, location(node, path) + ": " + path + ": " + what);
}

void ConfigReader::wrap(const YAML::Node& node, const std::string& path, const std::function<void()>& f) const {
  try {
    f();
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::kUsage) throw;
    std::string m = e.what();
    // Drop a leading "key: " or "a.b.key: " that names (a suffix of) `path`:
    // the located message names the full path itself.
    const auto colon = m.find(": ");
    if (colon != std::string::npos) {
      const std::string head = m.substr(0, colon);
      if (!head.empty() && head.find(' ') == std::string::npos &&
          (head == path ||
           (path.size() > head.size() && path.compare(path.size() - head.size(), head.size(), head) == 0 &&
            (path[path.size() - head.size() - 1] == '.'))))
        m = m.substr(colon + 2);
    }
    fail(node, path, m);
  }
}

void ConfigReader::require_map(const YAML::Node& node, const std::string& path) const {
  if (!node.IsDefined() || !node.IsMap()) fail(node, path, "got " + node_kind(node) + " (expected a map of keys)");
}

void ConfigReader::check_keys(const YAML::Node& node, const std::string& path,
                              const std::vector<std::string>& allowed) const {
  require_map(node, path);
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    const std::string sub = path.empty() ? key : path + "." + key;
    std::string what = "unknown key '" + key + "'";
    const std::string near = closest_match(key, allowed);
    if (!near.empty())
      what += " (did you mean '" + near + "'?)";
    else {
      what += " (expected one of:";
      for (const auto& a : allowed) what += " " + a;
      what += ")";
    }
    fail(it->first, sub, what);
  }
}

double ConfigReader::number(const YAML::Node& node, const std::string& path) const {
  if (!node.IsDefined() || !node.IsScalar()) fail(node, path, "got " + node_kind(node) + " (expected a number)");
  const std::string& s = node.Scalar();
  double v = 0.0;
  std::size_t used = 0;
  bool ok = true;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    ok = false;
  }
  if (ok && used != s.size()) ok = false;
  if (!ok) {
    // YAML spellings of infinity/NaN: reject as non-finite rather than as text.
    const std::string lower = [&] {
      std::string r = s;
      std::transform(r.begin(), r.end(), r.begin(), ::tolower);
      return r;
    }();
    if (lower == ".inf" || lower == "-.inf" || lower == "+.inf" || lower == ".nan")
      fail(node, path, "is " + s + " (expected a finite number)");
    fail(node, path, "got '" + s + "' (expected a number)");
  }
  if (!std::isfinite(v)) fail(node, path, "is " + s + " (expected a finite number)");
  return v;
}

double ConfigReader::number_or(const YAML::Node& map, const std::string& key, const std::string& path,
                               double fallback) const {
  const YAML::Node n = map[key];
  return n.IsDefined() ? number(n, path + "." + key) : fallback;
}

long ConfigReader::integer(const YAML::Node& node, const std::string& path, long lo, long hi) const {
  // Read through a double: exact up to kMaxInteger (< 2^53), the widest range there is.
  lo = std::max(lo, -kMaxInteger);
  hi = std::min(hi, kMaxInteger);
  const double v = number(node, path);
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
    fail(node, path,
         "is " + node.Scalar() + " (expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "])");
  return static_cast<long>(v);
}

long ConfigReader::integer_or(const YAML::Node& map, const std::string& key, const std::string& path, long fallback,
                              long lo, long hi) const {
  const YAML::Node n = map[key];
  return n.IsDefined() ? integer(n, path + "." + key, lo, hi) : fallback;
}

std::string ConfigReader::string(const YAML::Node& node, const std::string& path) const {
  if (!node.IsDefined() || !node.IsScalar()) fail(node, path, "got " + node_kind(node) + " (expected a string)");
  return node.Scalar();
}

std::string ConfigReader::string_or(const YAML::Node& map, const std::string& key, const std::string& path,
                                    const std::string& fallback) const {
  const YAML::Node n = map[key];
  return n.IsDefined() ? string(n, path + "." + key) : fallback;
}

Vec ConfigReader::vector(const YAML::Node& node, const std::string& path, int n, bool broadcast) const {
  if (broadcast && n >= 0 && node.IsDefined() && node.IsScalar()) return Vec::Constant(n, number(node, path));
  if (!node.IsDefined() || !node.IsSequence()) {
    fail(node, path,
         "got " + node_kind(node) + " (expected a list of " + (n >= 0 ? std::to_string(n) + " " : "") + "numbers" +
             (broadcast ? " or a single number" : "") + ")");
  }
  if (n >= 0 && static_cast<int>(node.size()) != n)
    fail(node, path, "has " + std::to_string(node.size()) + " entries (expected " + std::to_string(n) + ")");
  Vec v(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) v[i] = number(node[i], path + "[" + std::to_string(i) + "]");
  return v;
}

std::vector<std::string> ConfigReader::strings(const YAML::Node& node, const std::string& path, int n) const {
  if (!node.IsDefined() || !node.IsSequence())
    fail(node, path,
         "got " + node_kind(node) + " (expected a list of " + (n >= 0 ? std::to_string(n) + " " : "") + "strings)");
  if (n >= 0 && static_cast<int>(node.size()) != n)
    fail(node, path, "has " + std::to_string(node.size()) + " entries (expected " + std::to_string(n) + ")");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < node.size(); ++i) out.push_back(string(node[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

Mat ConfigReader::matrix(const YAML::Node& node, const std::string& path, int n) const {
  const std::string expected = "expected a number (times I), a list of " + std::to_string(n) +
                               " numbers (diagonal) or " + std::to_string(n) + " lists of " + std::to_string(n) +
                               " numbers";
  if (node.IsDefined() && node.IsScalar()) return number(node, path) * Mat::Identity(n, n);
  if (!node.IsDefined() || !node.IsSequence()) fail(node, path, "got " + node_kind(node) + " (" + expected + ")");
  if (static_cast<int>(node.size()) != n)
    fail(
        node, path,
        "has " + std::to_string(node.size()) + " entries for a " + std::to_string(n) + "-DOF model (" + expected + ")");
  bool rows = node.size() > 0 && node[0].IsSequence();
  if (!rows) return vector(node, path, n).asDiagonal();
  Mat A(n, n);
  for (int i = 0; i < n; ++i) {
    const std::string pi = path + "[" + std::to_string(i) + "]";
    if (!node[i].IsSequence()) fail(node[i], pi, "got " + node_kind(node[i]) + " (" + expected + ")");
    A.row(i) = vector(node[i], pi, n).transpose();
  }
  return A;
}

Mat ConfigReader::matrix_or(const YAML::Node& map, const std::string& key, const std::string& path, int n,
                            double fallback) const {
  const YAML::Node node = map[key];
  return node.IsDefined() ? matrix(node, path + "." + key, n) : fallback * Mat::Identity(n, n);
}

Mat ConfigReader::spd_matrix_or(const YAML::Node& map, const std::string& key, const std::string& path, int n,
                                double fallback) const {
  Mat A = matrix_or(map, key, path, n, fallback);
  const std::string p = path + "." + key;
  const YAML::Node node = map[key];
  wrap(node.IsDefined() ? node : map, p, [&] { check_spd(A, n, p); });
  return A;
}

// --- Duplicate keys ----------------------------------------------------------------

namespace {

/// How to reach a node from its parent: entry `index` of a list, or the key
/// or value of pair `index` of a map.
struct Step {
  bool map = false;
  long index = 0;
  bool key = false;
};

/// Follows the parser's events (an alias is one event: nothing is expanded,
/// so the work is linear in the text) and stops at the first key that its
/// mapping already holds.
class DuplicateKeyFinder final : public YAML::EventHandler {
 public:
  bool found() const { return found_; }
  const std::vector<Step>& steps() const { return steps_; }
  const YAML::Mark& first() const { return first_; }
  const YAML::Mark& second() const { return second_; }

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { leaf(mark, anchor, kNullKey); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const auto it = anchors_.find(anchor);
    leaf(mark, YAML::NullAnchor, it == anchors_.end() ? std::nullopt : std::optional<std::string>(it->second));
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor, const std::string& value) override {
    leaf(mark, anchor, value);
  }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    open(false);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    open(true);
  }
  void OnMapEnd() override { close(); }

 private:
  /// The text of a null key (`~:` or `: v`), distinct from any scalar's.
  static constexpr const char* kNullKey = "\x01~";

  struct Frame {
    bool map = false;
    long index = -1;      ///< the current child (in a map: its pair)
    bool at_key = false;  ///< in a map: the current child is the key of its pair
    std::map<std::string, YAML::Mark> keys;
  };

  /// Moves the innermost collection on to its next child; true when that child is a key.
  bool advance() {
    if (stack_.empty()) return false;
    Frame& f = stack_.back();
    if (!f.map) {
      ++f.index;
      return false;
    }
    f.at_key = !f.at_key;
    if (f.at_key) ++f.index;
    return f.at_key;
  }

  /// A scalar, null or alias node; `text` is its key text (none for an alias of a collection).
  void leaf(const YAML::Mark& mark, YAML::anchor_t anchor, const std::optional<std::string>& text) {
    if (found_) return;
    const bool is_key = advance();
    if (anchor != YAML::NullAnchor && text) anchors_[anchor] = *text;
    if (!is_key || !text) return;
    const auto [it, inserted] = stack_.back().keys.emplace(*text, mark);
    if (inserted) return;
    found_ = true;
    first_ = it->second;
    second_ = mark;
    for (const Frame& f : stack_) steps_.push_back({f.map, f.index, f.at_key});
  }

  void open(bool map) {
    if (found_) return;
    advance();
    stack_.push_back(Frame{map, -1, false, {}});
  }
  void close() {
    if (!found_ && !stack_.empty()) stack_.pop_back();
  }

  std::vector<Frame> stack_;
  std::map<YAML::anchor_t, std::string> anchors_;  ///< anchored scalars, for alias keys
  bool found_ = false;
  std::vector<Step> steps_;
  YAML::Mark first_, second_;
};

/// The key path of `steps` in the loaded tree: map keys joined by '.', list
/// entries by their `name` when they are maps with a scalar name, else `[i]`.
std::string key_path(const YAML::Node& root, const std::vector<Step>& steps, std::string path) {
  const auto add = [&](const std::string& k) { path += path.empty() ? k : "." + k; };
  const auto text = [](const YAML::Node& k) { return k.IsScalar() ? k.Scalar() : k.IsNull() ? "~" : "?"; };
  YAML::Node node;
  node.reset(root);  // reset, not =: assigning a Node would write into the tree
  for (const Step& st : steps) {
    const YAML::Node& view = node;  // const lookups never insert keys
    YAML::Node next;
    if (!st.map) {
      if (!view.IsSequence() || st.index >= static_cast<long>(view.size())) break;
      next.reset(view[static_cast<std::size_t>(st.index)]);
      const YAML::Node name = next.IsMap() ? static_cast<const YAML::Node&>(next)["name"] : YAML::Node();
      if (name.IsDefined() && name.IsScalar())
        add(name.Scalar());
      else
        path.append("[").append(std::to_string(st.index)).append("]");  // (not a + chain: GCC 12 -Wrestrict)
    } else {
      if (!view.IsMap() || st.index >= static_cast<long>(view.size())) break;
      auto it = view.begin();
      std::advance(it, st.index);
      add(text(it->first));
      next.reset(st.key ? it->first : it->second);
    }
    node.reset(next);
  }
  return path;
}

}  // namespace

namespace {

/// True when some mapping of `node`'s tree holds two keys of the same text
/// (the finder's rule: scalar text, null keys alike, other keys not
/// compared). A walk of the loaded tree, much cheaper than parsing the text
/// again; only for a document without anchors, whose tree is a tree (an alias
/// would be visited at each use).
bool tree_has_duplicate_key(const YAML::Node& node, std::vector<std::string_view>& keys) {
  if (node.IsSequence()) {
    for (const YAML::Node& child : node)
      if (tree_has_duplicate_key(child, keys)) return true;
    return false;
  }
  if (!node.IsMap()) return false;
  const std::size_t first = keys.size();
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (it->first.IsScalar())
      keys.push_back(it->first.Scalar());
    else if (it->first.IsNull())
      keys.push_back("\x01~");  // as DuplicateKeyFinder::kNullKey
  }
  std::sort(keys.begin() + static_cast<std::ptrdiff_t>(first), keys.end());
  const bool dup = std::adjacent_find(keys.begin() + static_cast<std::ptrdiff_t>(first), keys.end()) != keys.end();
  keys.resize(first);
  if (dup) return true;
  for (auto it = node.begin(); it != node.end(); ++it)
    if (tree_has_duplicate_key(it->first, keys) || tree_has_duplicate_key(it->second, keys)) return true;
  return false;
}

}  // namespace

std::optional<DuplicateKey> find_duplicate_key(const std::string& text, const YAML::Node& root,
                                               const std::string& prefix) {
  // yaml-cpp keeps every pair of a mapping, duplicates included, so the tree
  // answers "none" for a document without anchors; the event parse below
  // (linear in the text whatever the aliases) finds which key and where.
  if (text.find('&') == std::string::npos) {
    std::vector<std::string_view> keys;
    if (!tree_has_duplicate_key(root, keys)) return std::nullopt;
  }
  DuplicateKeyFinder finder;
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    parser.HandleNextDocument(finder);
  } catch (const YAML::Exception&) {
    // Not reached for text that YAML::Load accepted; what was seen so far still counts.
  }
  if (!finder.found()) return std::nullopt;
  return DuplicateKey{key_path(root, finder.steps(), prefix), finder.first(), finder.second()};
}

}  // namespace contrail
