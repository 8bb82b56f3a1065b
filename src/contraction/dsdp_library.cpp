#include "contraction/dsdp_library.hpp"

#include <dlfcn.h>

#include <string>

namespace contrail::detail {

namespace {

struct Loaded {
  DsdpLibrary functions;
  bool ok = false;
  std::string why;
};

// The shared library's name (its soname, found by CMake) and its full path:
// the name first, so that LD_LIBRARY_PATH is honoured, then the path found at
// configure time.
const Loaded& load() {
  static const Loaded loaded = [] {
    Loaded l;
    void* handle = nullptr;
    for (const char* candidate : {CONTRAIL_DSDP_SONAME, CONTRAIL_DSDP_PATH}) {
      handle = ::dlopen(candidate, RTLD_NOW | RTLD_LOCAL);
      if (handle != nullptr) break;
    }
    if (handle == nullptr) {
      const char* err = ::dlerror();
      l.why = std::string("DSDP (") + CONTRAIL_DSDP_SONAME + ") cannot be loaded: " + (err ? err : "unknown error");
      return l;
    }
    // The handle stays open for the life of the process (its static state included).
#define CONTRAIL_DSDP_FUNCTION(name)                                                   \
  l.functions.name = reinterpret_cast<decltype(&::name)>(::dlsym(handle, #name));      \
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
