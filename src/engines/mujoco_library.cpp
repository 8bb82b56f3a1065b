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
#endif

}  // namespace contrail::detail
