#include "core/shared_library.hpp"

#include <dlfcn.h>

namespace contrail::detail {

void* open_shared_library(const std::vector<std::string>& paths, bool global, std::string* why) {
  std::string first_failure;
  for (const std::string& path : paths) {
    if (path.empty()) continue;
    if (void* handle = ::dlopen(path.c_str(), RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL))) return handle;
    const char* err = ::dlerror();
    if (first_failure.empty()) first_failure = err ? err : path + ": cannot be loaded";
  }
  if (why) *why = first_failure.empty() ? "no library to load" : first_failure;
  return nullptr;
}

void* shared_symbol(void* handle, const char* name) { return handle ? ::dlsym(handle, name) : nullptr; }

}  // namespace contrail::detail
