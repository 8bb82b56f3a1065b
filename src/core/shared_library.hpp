#pragma once
/// @file
/// Shared libraries loaded when first needed (dlopen), internal. contrail
/// loads its optional and rarely used dependencies this way (DSDP, the
/// synthesis' fallback; NLopt, the tuner's; the URDF parser module with
/// urdfdom; MuJoCo, EGL and lodepng, a plant engine and its frames; the MPI
/// transport), so that a command that does not use them starts without
/// mapping them and their own dependencies: 34 libraries at start became 11
/// (bench/RESULTS.md, sessions 14 and 15), and 2 for the CLI (session 21).

#include <string>
#include <vector>

namespace contrail::detail {

/// The first of `paths` (file names, searched as dlopen searches, or paths)
/// that loads, with RTLD_NOW and RTLD_GLOBAL when `global` (its symbols then
/// serve libraries loaded later, as MuJoCo's GL loader needs of EGL), else
/// RTLD_LOCAL. It stays loaded for the life of the process. nullptr when none
/// loads; `why` then holds the first failure's reason.
void* open_shared_library(const std::vector<std::string>& paths, bool global, std::string* why);

/// One of contrail's own modules: a shared library built with it and loaded
/// at run time (the MPI transport, the URDF parser), with one entry point.
struct ModuleSpec {
  const char* what;       ///< its name in messages, e.g. "URDF parser"
  const char* env;        ///< the environment variable that names its path
  const char* file;       ///< its file name, e.g. "libcontrail_urdf_parser.so"
  const char* libdir;     ///< the installation's library folder, relative to the prefix
  const char* installed;  ///< the configured installation path
  const char* built;      ///< the build tree's path
  const char* symbol;     ///< the entry point (C linkage)
};

/// Where the module may be, in the order open_shared_library tries them: the
/// path in `env` when it is set, and then nowhere else; otherwise `file` next
/// to the shared object this code is linked into, when it is one (the Python
/// extension: its package folder), next to the running program (the build
/// tree's apps/), in <prefix>/`libdir`/contrail/ of the program's installation
/// prefix, then `installed` and `built` (for other programs that link
/// contrail).
std::vector<std::string> module_candidates(const ModuleSpec& m);

/// The module's entry point, loaded (RTLD_GLOBAL when `global`); nullptr when
/// the module or its entry point cannot be found, with the one-line reason in
/// *why ("the WHAT module FILE cannot be loaded (...); set ENV to its path").
void* module_entry_point(const ModuleSpec& m, bool global, std::string* why);

/// The address of `name` in `handle` (a function or a variable), or nullptr.
void* shared_symbol(void* handle, const char* name);

/// shared_symbol as the pointer type F (decltype(&function) or decltype(&variable)).
template <class F>
F shared_symbol_as(void* handle, const char* name) {
  return reinterpret_cast<F>(shared_symbol(handle, name));
}

/// A table of functions (`Functions`, a struct of function pointers) loaded
/// from one library, or why it could not be.
template <class Functions>
struct LoadedLibrary {
  Functions functions;
  bool ok = false;
  std::string why;  ///< one line, when !ok
};

/// Opens the first of `paths` that loads (open_shared_library) and fills the
/// table with `resolve(handle, functions)`, which returns the name of the first
/// symbol it cannot find, or nullptr when it found them all. `label` names the
/// library in the reason ("MuJoCo (libmujoco.so.2.2.2)").
template <class Functions, class Resolve>
LoadedLibrary<Functions> load_library(const std::vector<std::string>& paths, bool global, const std::string& label,
                                      Resolve resolve) {
  LoadedLibrary<Functions> l;
  std::string err;
  void* handle = open_shared_library(paths, global, &err);
  if (handle == nullptr) {
    l.why = label + " cannot be loaded: " + err;
  } else if (const char* missing = resolve(handle, l.functions)) {
    l.why = label + " has no symbol " + missing;
  } else {
    l.ok = true;
  }
  return l;
}

/// The table when it loaded, else nullptr with the reason in *why (when why is given).
template <class Functions>
const Functions* loaded_functions(const LoadedLibrary<Functions>& l, const char** why) {
  if (l.ok) return &l.functions;
  if (why) *why = l.why.c_str();
  return nullptr;
}

}  // namespace contrail::detail
