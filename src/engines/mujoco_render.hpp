#pragma once
/// @file
/// Offscreen rendering of a MuJoCo model's state to PNG (issue 13, `contrail run --frames`).
/// Internal: compiled only when MuJoCo is found.
///
/// The GL context is EGL's, on Mesa's surfaceless platform: no display, no window, no X server;
/// without a GPU (/dev/dri) Mesa draws with its software rasteriser llvmpipe. Where the
/// surfaceless platform is missing (a non-Mesa EGL), EGL's device platform is tried, then the
/// default display. EGL is loaded on first use (engines/mujoco_library.hpp) with RTLD_GLOBAL, so
/// that MuJoCo 2.2.2's GL loader finds `eglGetProcAddress` in the process; MuJoCo renders into its
/// own framebuffer object, sized here to the frame.

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

namespace contrail {

/// "" when an offscreen GL context can be made here (with what MuJoCo needs: OpenGL 1.5,
/// ARB_framebuffer_object, ARB_vertex_buffer_object), else a one-line reason ("no EGL display:
/// ..."). Never throws. The probe runs once per process; the answer is cached.
std::string offscreen_unavailable_reason();

/// Offscreen MuJoCo renderer (software GL). One per thread; not copyable.
///
/// The model passed to the constructor must outlive the renderer. Each frame is drawn from a free
/// camera that frames the whole model (`mjv_defaultFreeCamera`: looking at m->stat.center from
/// 1.5 m->stat.extent, at the model's visual azimuth and elevation), with MuJoCo's default
/// visualisation options, plus the bodies' inertia boxes (mjVIS_INERTIA) when no body other than
/// the world has a visible geom (URDF robots without meshes). Rendering is deterministic: the same
/// state gives the same pixels.
class OffscreenRenderer {
 public:
  /// Throws contrail::Error (kUsage) with a one-line reason when width or height is not in
  /// [1, the GL's maximum renderbuffer size] or when no offscreen GL context can be made
  /// (the reason of offscreen_unavailable_reason()).
  OffscreenRenderer(const mjModel* m, int width, int height);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  int width() const;
  int height() const;

  /// Renders the state in d (after mj_forward or mj_kinematics) and returns its pixels: RGB, 8 bits
  /// a channel, width() * height() * 3 bytes, top row first. d's scratch stack is used while the
  /// scene is built (then restored), so d must not be in use by another thread meanwhile.
  std::vector<unsigned char> render_rgb(const mjData* d);

  /// Renders as render_rgb and writes the frame to `path` as an RGB PNG. Throws contrail::Error
  /// (kIo) when the file cannot be written.
  void write_png(const mjData* d, const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace contrail
