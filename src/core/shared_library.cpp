#include "core/shared_library.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>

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

std::vector<std::string> module_candidates(const ModuleSpec& m) {
  if (const char* path = std::getenv(m.env); path && *path) return {path};  // that one only
  std::vector<std::string> out;
  // Next to the shared object holding this code, when it is one (the Python
  // extension, which carries the modules in its package folder).
  Dl_info self{};
  if (::dladdr(reinterpret_cast<void*>(&module_entry_point), &self) != 0 && self.dli_fname != nullptr) {
    const std::string so(self.dli_fname);
    if (so.find(".so") != std::string::npos && so.find('/') != std::string::npos)
      out.push_back(so.substr(0, so.find_last_of('/') + 1) + m.file);
  }
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    std::string dir(exe, static_cast<std::size_t>(n));
    dir.erase(dir.find_last_of('/') + 1);
    out.push_back(dir + m.file);
    out.push_back(dir + "../" + m.libdir + "/contrail/" + m.file);
  }
  out.emplace_back(m.installed);
  out.emplace_back(m.built);
  return out;
}

void* module_entry_point(const ModuleSpec& m, bool global, std::string* why) {
  std::string err;
  void* handle = open_shared_library(module_candidates(m), global, &err);
  void* entry = shared_symbol(handle, m.symbol);
  if (why && handle == nullptr)
    *why = std::string("the ") + m.what + " module " + m.file + " cannot be loaded (" + err + "); set " + m.env +
           " to its path";
  else if (why && entry == nullptr)
    *why = std::string("the ") + m.what + " module has no function " + m.symbol;
  return entry;
}

void* shared_symbol(void* handle, const char* name) { return handle ? ::dlsym(handle, name) : nullptr; }

}  // namespace contrail::detail
