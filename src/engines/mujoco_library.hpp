#pragma once
/// @file
/// MuJoCo, EGL and lodepng, loaded when first used (internal to engines/). A
/// build with MuJoCo compiles against its headers but does not link it: the
/// library (and its qhull, ccd, tinyxml2) is loaded when a scenario first asks
/// for the MuJoCo engine, EGL when frames are first drawn and lodepng when the
/// first is written (it brings libstdc++'s shared library), so that the commands
/// that use neither (nearly all) do not map them at start (about 0.6 ms of each
/// `contrail` process, bench/RESULTS.md, session 14). The functions keep their
/// own names and signatures (mujoco/mujoco.h, EGL/egl.h), as members.

#include <mujoco/mujoco.h>
#if CONTRAIL_MUJOCO_RENDER
#include <EGL/egl.h>
#include <lodepng.h>
#endif

namespace contrail::detail {

struct MujocoLibrary {
#define CONTRAIL_MUJOCO_FUNCTION(name) decltype(&::name) name = nullptr;
#include "engines/mujoco_functions.inc"
#undef CONTRAIL_MUJOCO_FUNCTION
  /// MuJoCo's warning hook (a variable of the library: mju_user_warning).
  decltype(&::mju_user_warning) user_warning = nullptr;
};

/// MuJoCo's functions, loaded on the first call (thread-safe). Throws a usage
/// Error with a one-line reason when the library or a function cannot be loaded.
const MujocoLibrary& mujoco_library();

/// nullptr and a one-line reason in *why when MuJoCo cannot be loaded; never throws.
const MujocoLibrary* try_mujoco_library(const char** why);

#if CONTRAIL_MUJOCO_RENDER
struct EglLibrary {
#define CONTRAIL_EGL_FUNCTION(name) decltype(&::name) name = nullptr;
#include "engines/egl_functions.inc"
#undef CONTRAIL_EGL_FUNCTION
};

/// EGL's functions, loaded on the first call with RTLD_GLOBAL (MuJoCo's GL
/// loader looks up eglGetProcAddress in the process). nullptr and a one-line
/// reason in *why when it cannot be loaded; never throws.
const EglLibrary* egl_library(const char** why);

/// The two lodepng functions the frames use.
struct LodepngLibrary {
  decltype(&::lodepng_encode24) encode24 = nullptr;
  decltype(&::lodepng_error_text) error_text = nullptr;
};

/// lodepng, loaded on the first call. nullptr and a one-line reason in *why
/// when it cannot be loaded; never throws.
const LodepngLibrary* lodepng_library(const char** why);
#endif

}  // namespace contrail::detail
