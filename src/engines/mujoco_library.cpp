#include "engines/mujoco_library.hpp"

#include <string>

#include "contrail/core/error.hpp"
#include "core/shared_library.hpp"

namespace contrail::detail {

namespace {

template <class Functions>
struct Loaded {
  Functions functions;
  bool ok = false;
  std::string why;
};

const Loaded<MujocoLibrary>& load_mujoco() {
  static const Loaded<MujocoLibrary> loaded = [] {
    Loaded<MujocoLibrary> l;
    std::string err;
    void* handle = open_shared_library({CONTRAIL_MUJOCO_SONAME, CONTRAIL_MUJOCO_PATH}, false, &err);
    if (handle == nullptr) {
      l.why = std::string("MuJoCo (") + CONTRAIL_MUJOCO_SONAME + ") cannot be loaded: " + err;
      return l;
    }
#define CONTRAIL_MUJOCO_FUNCTION(name)                                                     \
  l.functions.name = shared_symbol_as<decltype(&::name)>(handle, #name);                   \
  if (l.functions.name == nullptr) {                                                       \
    l.why = std::string("MuJoCo (") + CONTRAIL_MUJOCO_SONAME + ") has no function " #name; \
    return l;                                                                              \
  }
#include "engines/mujoco_functions.inc"
#undef CONTRAIL_MUJOCO_FUNCTION
    l.functions.user_warning = shared_symbol_as<decltype(&::mju_user_warning)>(handle, "mju_user_warning");
    if (l.functions.user_warning == nullptr) {
      l.why = std::string("MuJoCo (") + CONTRAIL_MUJOCO_SONAME + ") has no variable mju_user_warning";
      return l;
    }
    l.ok = true;
    return l;
  }();
  return loaded;
}

}  // namespace

const MujocoLibrary* try_mujoco_library(const char** why) {
  const auto& l = load_mujoco();
  if (!l.ok) {
    if (why) *why = l.why.c_str();
    return nullptr;
  }
  return &l.functions;
}

const MujocoLibrary& mujoco_library() {
  const char* why = nullptr;
  const MujocoLibrary* lib = try_mujoco_library(&why);
  if (lib == nullptr) throw_usage(std::string("plant.engine: ") + why);
  return *lib;
}

#if CONTRAIL_MUJOCO_RENDER
const EglLibrary* egl_library(const char** why) {
  static const Loaded<EglLibrary> loaded = [] {
    Loaded<EglLibrary> l;
    std::string err;
    void* handle = open_shared_library({CONTRAIL_EGL_SONAME, CONTRAIL_EGL_PATH}, true, &err);
    if (handle == nullptr) {
      l.why = std::string("EGL (") + CONTRAIL_EGL_SONAME + ") cannot be loaded: " + err;
      return l;
    }
#define CONTRAIL_EGL_FUNCTION(name)                                                  \
  l.functions.name = shared_symbol_as<decltype(&::name)>(handle, #name);             \
  if (l.functions.name == nullptr) {                                                 \
    l.why = std::string("EGL (") + CONTRAIL_EGL_SONAME + ") has no function " #name; \
    return l;                                                                        \
  }
#include "engines/egl_functions.inc"
#undef CONTRAIL_EGL_FUNCTION
    l.ok = true;
    return l;
  }();
  if (!loaded.ok) {
    if (why) *why = loaded.why.c_str();
    return nullptr;
  }
  return &loaded.functions;
}
#endif

}  // namespace contrail::detail
