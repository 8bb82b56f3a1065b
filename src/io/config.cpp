/// @file
/// ConfigNode (contrail/io/config.hpp): a YAML node, its key path and the
/// ConfigReader that locates its messages. Every reading method forwards to
/// ConfigReader, so messages are the loader's own, word for word.

#include "contrail/io/config.hpp"

#include "io/config_reader.hpp"

namespace contrail {

struct ConfigNode::Impl {
  std::shared_ptr<const ConfigReader> reader;
  YAML::Node node;  ///< shares the tree; only read through const references (no insertion)
  std::string path;
};

namespace {

/// map[key] through the const operator (which inserts nothing); absent for a
/// scalar, which yaml-cpp would refuse with an exception.
YAML::Node lookup(const YAML::Node& map, const std::string& key) {
  return map.IsDefined() && map.IsScalar() ? YAML::Node(YAML::NodeType::Undefined) : map[key];
}

}  // namespace

ConfigNode::ConfigNode(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
ConfigNode::~ConfigNode() = default;

ConfigNode ConfigNodeAccess::make(std::shared_ptr<const ConfigReader> reader, const YAML::Node& node,
                                  std::string path) {
  // Copy-constructed: assigning a Node would write into the tree, and reset()
  // refuses the invalid node that yaml-cpp gives for an absent key.
  return ConfigNode(
      std::make_shared<const ConfigNode::Impl>(ConfigNode::Impl{std::move(reader), node, std::move(path)}));
}

const std::string& ConfigNode::path() const { return impl_->path; }
std::string ConfigNode::location() const { return impl_->reader->location(impl_->node, impl_->path); }

bool ConfigNode::defined() const { return impl_->node.IsDefined(); }
bool ConfigNode::is_null() const { return impl_->node.IsDefined() && impl_->node.IsNull(); }
bool ConfigNode::is_scalar() const { return impl_->node.IsDefined() && impl_->node.IsScalar(); }
bool ConfigNode::is_list() const { return impl_->node.IsDefined() && impl_->node.IsSequence(); }
bool ConfigNode::is_map() const { return impl_->node.IsDefined() && impl_->node.IsMap(); }
std::size_t ConfigNode::size() const { return is_list() || is_map() ? impl_->node.size() : 0; }
std::string ConfigNode::scalar() const { return is_scalar() ? impl_->node.Scalar() : std::string(); }

bool ConfigNode::has(const std::string& key) const { return lookup(impl_->node, key).IsDefined(); }

ConfigNode ConfigNode::child(const std::string& key) const {
  return ConfigNodeAccess::make(impl_->reader, lookup(impl_->node, key), impl_->path + "." + key);
}

ConfigNode ConfigNode::child_or_self(const std::string& key) const {
  return has(key) ? child(key) : with_path(impl_->path + "." + key);
}

ConfigNode ConfigNode::entry(std::size_t k) const {
  std::string path = impl_->path;
  path.append("[").append(std::to_string(k)).append("]");  // (not a + chain: GCC 12 -Wrestrict)
  const YAML::Node n = is_list() ? impl_->node[k] : YAML::Node(YAML::NodeType::Undefined);
  return ConfigNodeAccess::make(impl_->reader, n, std::move(path));
}

ConfigNode ConfigNode::with_path(std::string path) const {
  return ConfigNodeAccess::make(impl_->reader, impl_->node, std::move(path));
}

std::vector<std::string> ConfigNode::keys() const {
  std::vector<std::string> out;
  if (!is_map()) return out;
  for (auto it = impl_->node.begin(); it != impl_->node.end(); ++it)
    out.push_back(it->first.IsScalar() ? it->first.Scalar() : std::string());
  return out;
}

void ConfigNode::require_map() const { impl_->reader->require_map(impl_->node, impl_->path); }
void ConfigNode::check_keys(const std::vector<std::string>& allowed) const {
  impl_->reader->check_keys(impl_->node, impl_->path, allowed);
}

double ConfigNode::number() const { return impl_->reader->number(impl_->node, impl_->path); }
double ConfigNode::number_or(const std::string& key, double fallback) const {
  return impl_->reader->number_or(impl_->node, key, impl_->path, fallback);
}
long ConfigNode::integer(long lo, long hi) const { return impl_->reader->integer(impl_->node, impl_->path, lo, hi); }
long ConfigNode::integer_or(const std::string& key, long fallback, long lo, long hi) const {
  return impl_->reader->integer_or(impl_->node, key, impl_->path, fallback, lo, hi);
}
std::string ConfigNode::string() const { return impl_->reader->string(impl_->node, impl_->path); }
std::string ConfigNode::string_or(const std::string& key, const std::string& fallback) const {
  return impl_->reader->string_or(impl_->node, key, impl_->path, fallback);
}
Vec ConfigNode::vector(int n, bool broadcast) const {
  return impl_->reader->vector(impl_->node, impl_->path, n, broadcast);
}
std::vector<std::string> ConfigNode::strings(int n) const {
  return impl_->reader->strings(impl_->node, impl_->path, n);
}
Mat ConfigNode::matrix(int n) const { return impl_->reader->matrix(impl_->node, impl_->path, n); }
Mat ConfigNode::matrix_or(const std::string& key, int n, double fallback) const {
  return impl_->reader->matrix_or(impl_->node, key, impl_->path, n, fallback);
}
Mat ConfigNode::spd_matrix_or(const std::string& key, int n, double fallback) const {
  return impl_->reader->spd_matrix_or(impl_->node, key, impl_->path, n, fallback);
}

void ConfigNode::fail(const std::string& what) const { impl_->reader->fail(impl_->node, impl_->path, what); }
void ConfigNode::wrap(const std::function<void()>& f) const { impl_->reader->wrap(impl_->node, impl_->path, f); }

}  // namespace contrail
