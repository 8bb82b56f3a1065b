#include "engines/mujoco_library.hpp"

#include <string>

#include "contrail/core/error.hpp"
#include "core/shared_library.hpp"

namespace contrail::detail {

const MujocoLibrary* try_mujoco_library(const char** why) {
  static const LoadedLibrary<MujocoLibrary> loaded = load_library<MujocoLibrary>(
      {CONTRAIL_MUJOCO_SONAME, CONTRAIL_MUJOCO_PATH}, false, "MuJoCo (" CONTRAIL_MUJOCO_SONAME ")",
      [](void* handle, MujocoLibrary& f) -> const char* {
#define CONTRAIL_MUJOCO_FUNCTION(name) \
  if (!(f.name = shared_symbol_as<decltype(&::name)>(handle, #name))) return #name;
#include "engines/mujoco_functions.inc"
#undef CONTRAIL_MUJOCO_FUNCTION
        f.user_warning = shared_symbol_as<decltype(&::mju_user_warning)>(handle, "mju_user_warning");
        return f.user_warning ? nullptr : "mju_user_warning";
      });
  return loaded_functions(loaded, why);
}

const MujocoLibrary& mujoco_library() {
  const char* why = nullptr;
  const MujocoLibrary* lib = try_mujoco_library(&why);
  if (lib == nullptr) throw_usage(std::string("plant.engine: ") + why);
  return *lib;
}

#if CONTRAIL_MUJOCO_RENDER
const EglLibrary* egl_library(const char** why) {
  // RTLD_GLOBAL: MuJoCo's GL loader looks up eglGetProcAddress in the process.
  static const LoadedLibrary<EglLibrary> loaded =
      load_library<EglLibrary>({CONTRAIL_EGL_SONAME, CONTRAIL_EGL_PATH}, true, "EGL (" CONTRAIL_EGL_SONAME ")",
                               [](void* handle, EglLibrary& f) -> const char* {
#define CONTRAIL_EGL_FUNCTION(name) \
  if (!(f.name = shared_symbol_as<decltype(&::name)>(handle, #name))) return #name;
#include "engines/egl_functions.inc"
#undef CONTRAIL_EGL_FUNCTION
                                 return nullptr;
                               });
  return loaded_functions(loaded, why);
}

const LodepngLibrary* lodepng_library(const char** why) {
  // Debian's build gives lodepng's C functions C++ linkage (the header declares
  // them outside extern "C"): the mangled names first, then the plain ones.
  static const LoadedLibrary<LodepngLibrary> loaded = load_library<LodepngLibrary>(
      {CONTRAIL_LODEPNG_SONAME, CONTRAIL_LODEPNG_PATH}, false, "lodepng (" CONTRAIL_LODEPNG_SONAME ")",
      [](void* handle, LodepngLibrary& f) -> const char* {
        const auto find = [handle]<class F>(F& fn, const char* mangled, const char* plain) {
          fn = shared_symbol_as<F>(handle, mangled);
          if (!fn) fn = shared_symbol_as<F>(handle, plain);
          return fn != nullptr;
        };
        if (!find(f.encode24, "_Z16lodepng_encode24PPhPmPKhjj", "lodepng_encode24")) return "lodepng_encode24";
        if (!find(f.error_text, "_Z18lodepng_error_textj", "lodepng_error_text")) return "lodepng_error_text";
        return nullptr;
      });
  return loaded_functions(loaded, why);
}
#endif

}  // namespace contrail::detail
