#include "contraction/dsdp_library.hpp"

#include <string>

#include "core/shared_library.hpp"

namespace contrail::detail {

namespace {

struct Loaded {
  DsdpLibrary functions;
  bool ok = false;
  std::string why;
};

// The shared library's name (the file CMake found, its soname on Debian) first,
// so that LD_LIBRARY_PATH is honoured, then its full path found at configure time.
const Loaded& load() {
  static const Loaded loaded = [] {
    Loaded l;
    std::string err;
    void* handle = open_shared_library({CONTRAIL_DSDP_SONAME, CONTRAIL_DSDP_PATH}, false, &err);
    if (handle == nullptr) {
      l.why = std::string("DSDP (") + CONTRAIL_DSDP_SONAME + ") cannot be loaded: " + err;
      return l;
    }
#define CONTRAIL_DSDP_FUNCTION(name)                                                   \
  l.functions.name = shared_symbol_as<decltype(&::name)>(handle, #name);               \
  if (l.functions.name == nullptr) {                                                   \
    l.why = std::string("DSDP (") + CONTRAIL_DSDP_SONAME + ") has no function " #name; \
    return l;                                                                          \
  }
#include "contraction/dsdp_functions.inc"
#undef CONTRAIL_DSDP_FUNCTION
    l.ok = true;
    return l;
  }();
  return loaded;
}

}  // namespace

const DsdpLibrary* dsdp_library(const char** why) {
  const Loaded& l = load();
  if (!l.ok) {
    if (why != nullptr) *why = l.why.c_str();
    return nullptr;
  }
  return &l.functions;
}

}  // namespace contrail::detail
