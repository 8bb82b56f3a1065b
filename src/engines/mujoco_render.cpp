#include "engines/mujoco_render.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "contrail/core/error.hpp"
#include "engines/mujoco_library.hpp"

namespace contrail {
namespace {

// EGL and MuJoCo, loaded when first used (engines/mujoco_library.hpp). GlContext::open()
// loads EGL before any other EGL call here.
const detail::EglLibrary& egl() {
  const char* why = nullptr;
  const detail::EglLibrary* lib = detail::egl_library(&why);
  if (lib == nullptr) throw_usage(std::string("offscreen rendering unavailable: ") + why);
  return *lib;
}
const detail::MujocoLibrary& mjl() { return detail::mujoco_library(); }

const detail::LodepngLibrary& lodepng() {
  const char* why = nullptr;
  const detail::LodepngLibrary* lib = detail::lodepng_library(&why);
  if (lib == nullptr) throw_usage(std::string("PNG frames unavailable: ") + why);
  return *lib;
}

// The few GL names used here (GLenum values of the OpenGL specification), called through
// eglGetProcAddress so that no GL library is linked besides libEGL.
constexpr unsigned kGlVersion = 0x1F02;
constexpr unsigned kGlRenderer = 0x1F01;
constexpr unsigned kGlExtensions = 0x1F03;
constexpr unsigned kGlMaxRenderbufferSize = 0x84E8;
using GlGetString = const unsigned char* (*)(unsigned);
using GlGetIntegerv = void (*)(unsigned, int*);

std::string hex(EGLint code) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", static_cast<unsigned>(code));
  return buf;
}

std::string egl_failure(const std::string& what) {
  return what + " failed (EGL error " + hex(egl().eglGetError()) + ")";
}

// Whether the space-separated list `list` names `name`.
bool has_token(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool starts = p == list || p[-1] == ' ';
    const bool ends = p[n] == '\0' || p[n] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

// An initialized display: Mesa's surfaceless platform, else EGL's device platform (each device),
// else the default display. EGL_NO_DISPLAY, with the attempts in `why`, when none initializes.
EGLDisplay open_display(std::string& why) {
  const char* client = egl().eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  const auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(egl().eglGetProcAddress("eglGetPlatformDisplayEXT"));
  std::string tried;
  const auto init = [&tried](EGLDisplay dpy, const std::string& name) {
    if (dpy == EGL_NO_DISPLAY) {
      tried += (tried.empty() ? "" : ", ") + name + " (no display)";
      return false;
    }
    EGLint major = 0, minor = 0;
    if (egl().eglInitialize(dpy, &major, &minor) == EGL_TRUE) return true;
    tried += (tried.empty() ? "" : ", ") + name + " (EGL error " + hex(egl().eglGetError()) + ")";
    return false;
  };
  if (get_platform_display != nullptr && has_token(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay dpy = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (init(dpy, "surfaceless platform")) return dpy;
  }
  const auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(egl().eglGetProcAddress("eglQueryDevicesEXT"));
  if (get_platform_display != nullptr && query_devices != nullptr && has_token(client, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (query_devices(16, devices, &count) == EGL_TRUE) {
      for (EGLint i = 0; i < count; ++i) {
        EGLDisplay dpy = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (init(dpy, "device " + std::to_string(i))) return dpy;
      }
    }
  }
  EGLDisplay dpy = egl().eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (init(dpy, "default display")) return dpy;
  why = "no EGL display could be initialized (tried: " + tried + ")";
  return EGL_NO_DISPLAY;
}

// The process's display, initialized once and shared by every context, never terminated: Mesa
// finalizes it at exit. (eglTerminate is not reference-counted, so a display per renderer would
// end the other renderers' contexts; terminating it with the last one would load the driver again
// for the next, and Mesa 22.3 leaks a little at each eglTerminate.)
EGLDisplay shared_display(std::string& why) {
  static std::mutex mutex;
  static EGLDisplay display = EGL_NO_DISPLAY;
  const std::lock_guard<std::mutex> lock(mutex);
  if (display == EGL_NO_DISPLAY) display = open_display(why);
  return display;
}

// An EGL context with desktop OpenGL (compatibility profile, as MuJoCo's fixed-function renderer
// needs), current on this thread with no surface: MuJoCo draws into its own framebuffer object.
class GlContext {
 public:
  // "" on success, else why not (the object then holds nothing).
  std::string open() {
    const char* egl_why = nullptr;
    if (detail::egl_library(&egl_why) == nullptr) return egl_why;
    std::string why;
    display_ = shared_display(why);
    if (display_ == EGL_NO_DISPLAY) return why;
    why = create();
    if (!why.empty()) close();
    return why;
  }

  void close() {
    if (display_ == EGL_NO_DISPLAY) return;
    if (context_ != EGL_NO_CONTEXT) {
      if (egl().eglGetCurrentContext() == context_)
        egl().eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      egl().eglDestroyContext(display_, context_);
      context_ = EGL_NO_CONTEXT;
    }
    display_ = EGL_NO_DISPLAY;
  }

  // Makes the context current on this thread (cheap when it already is).
  std::string make_current() const {
    if (egl().eglGetCurrentContext() == context_) return "";
    if (egl().eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE) return "";
    return egl_failure("eglMakeCurrent");
  }

  GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;
  ~GlContext() { close(); }

  // With the context current: "" when the GL has what MuJoCo 2.2.2's mjr_makeContext requires
  // (OpenGL 1.5, ARB_framebuffer_object, ARB_vertex_buffer_object; it would otherwise end the
  // process through mju_error), else why not. Sets max_size to GL_MAX_RENDERBUFFER_SIZE.
  static std::string check_gl(int& max_size) {
    const auto get_string = reinterpret_cast<GlGetString>(egl().eglGetProcAddress("glGetString"));
    const auto get_integer = reinterpret_cast<GlGetIntegerv>(egl().eglGetProcAddress("glGetIntegerv"));
    if (get_string == nullptr || get_integer == nullptr) return "the EGL context has no OpenGL functions";
    const char* version = reinterpret_cast<const char*>(get_string(kGlVersion));
    const char* renderer = reinterpret_cast<const char*>(get_string(kGlRenderer));
    const std::string name =
        std::string("OpenGL ") + (version ? version : "?") + " (" + (renderer ? renderer : "?") + ")";
    int major = 0, minor = 0;
    if (version == nullptr || std::sscanf(version, "%d.%d", &major, &minor) != 2)
      return "the EGL context reports no OpenGL version";
    if (major < 1 || (major == 1 && minor < 5)) return name + ": MuJoCo needs OpenGL 1.5";
    const char* extensions = reinterpret_cast<const char*>(get_string(kGlExtensions));
    for (const char* ext : {"GL_ARB_framebuffer_object", "GL_ARB_vertex_buffer_object"})
      if (!has_token(extensions, ext)) return name + ": MuJoCo needs " + std::string(ext);
    max_size = 0;
    get_integer(kGlMaxRenderbufferSize, &max_size);
    return "";
  }

 private:
  std::string create() {
    if (egl().eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) return egl_failure("egl().eglBindAPI(EGL_OPENGL_API)");
    // clang-format off
    const EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                 EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_DEPTH_SIZE, 24,
                                 EGL_NONE};
    // clang-format on
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (egl().eglChooseConfig(display_, attributes, &config, 1, &count) != EGL_TRUE || count < 1) {
      // Surfaceless Mesa may offer no config: a context without one (MuJoCo draws offscreen).
      if (!has_token(egl().eglQueryString(display_, EGL_EXTENSIONS), "EGL_KHR_no_config_context"))
        return "no EGL configuration with desktop OpenGL";
      config = EGL_NO_CONFIG_KHR;
    }
    context_ = egl().eglCreateContext(display_, config, EGL_NO_CONTEXT, nullptr);
    if (context_ == EGL_NO_CONTEXT) return egl_failure("eglCreateContext (desktop OpenGL)");
    return make_current();
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

// Whether a body other than the world has a geom that the default options draw.
bool has_visible_body_geom(const mjModel* m, const mjvOption& opt) {
  for (int i = 0; i < m->ngeom; ++i) {
    if (m->geom_bodyid[i] == 0) continue;
    const int group = m->geom_group[i];
    if (group < 0 || group >= mjNGROUP || opt.geomgroup[group] == 0) continue;
    const int mat = m->geom_matid[i];
    const float alpha = mat >= 0 ? m->mat_rgba[4 * mat + 3] : m->geom_rgba[4 * i + 3];
    if (alpha > 0) return true;
  }
  return false;
}

}  // namespace

std::string offscreen_unavailable_reason() {
  static const std::string reason = [] {
    GlContext context;
    std::string why = context.open();
    int max_size = 0;
    if (why.empty()) why = GlContext::check_gl(max_size);
    return why.empty() ? why : "offscreen rendering unavailable: " + why;
  }();
  return reason;
}

struct OffscreenRenderer::Impl {
  const mjModel* model = nullptr;
  int width = 0;
  int height = 0;
  GlContext gl;
  mjvScene scene;
  mjrContext render;
  mjvCamera camera;
  mjvOption option;
  bool scene_made = false;
  bool render_made = false;
  std::vector<unsigned char> rgb;  // the frame as read, rows bottom-up

  // Before gl closes (members are destroyed after this body): the render context's GL objects
  // are freed in its own GL context.
  ~Impl() {
    if (render_made && gl.make_current().empty()) mjl().mjr_freeContext(&render);
    if (scene_made) mjl().mjv_freeScene(&scene);
  }
};

OffscreenRenderer::OffscreenRenderer(const mjModel* m, int width, int height) : impl_(std::make_unique<Impl>()) {
  if (m == nullptr) throw_usage("offscreen renderer: no MuJoCo model");
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width < 1 || height < 1)
    throw_usage("offscreen renderer: frame size " + size + " (expected at least 1 pixel a side)");
  const std::string why = impl_->gl.open();
  if (!why.empty()) throw_usage("offscreen rendering unavailable: " + why);
  int max_size = 0;
  const std::string gl_why = GlContext::check_gl(max_size);
  if (!gl_why.empty()) throw_usage("offscreen rendering unavailable: " + gl_why);
  if (width > max_size || height > max_size)
    throw_usage("offscreen renderer: frame size " + size + " (expected at most " + std::to_string(max_size) +
                " pixels a side, this GL's largest buffer)");
  Impl& r = *impl_;
  r.model = m;
  r.width = width;
  r.height = height;
  r.rgb.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);

  // mjr_makeContext sizes the offscreen buffer from the model's visual settings: a copy of the
  // model carries the frame's size (MuJoCo 2.2.2 has no mjr_resizeOffscreen), then goes.
  const std::unique_ptr<mjModel, void (*)(mjModel*)> sized(mjl().mj_copyModel(nullptr, m), mjl().mj_deleteModel);
  if (!sized) throw Error(ErrorKind::kInternal, "offscreen renderer: copying the MuJoCo model failed");
  sized->vis.global.offwidth = width;
  sized->vis.global.offheight = height;

  mjl().mjv_defaultOption(&r.option);
  if (!has_visible_body_geom(m, r.option)) r.option.flags[mjVIS_INERTIA] = 1;
  mjl().mjv_defaultFreeCamera(m, &r.camera);
  mjl().mjv_defaultScene(&r.scene);
  mjl().mjr_defaultContext(&r.render);
  // Room for every geom, an inertia box per body, and MuJoCo's decorations.
  mjl().mjv_makeScene(m, &r.scene, 1000 + m->ngeom + 2 * m->nbody);
  r.scene_made = true;
  mjl().mjr_makeContext(sized.get(), &r.render, mjFONTSCALE_100);
  r.render_made = true;
  mjl().mjr_setBuffer(mjFB_OFFSCREEN, &r.render);
  if (r.render.currentBuffer != mjFB_OFFSCREEN || r.render.offWidth != width || r.render.offHeight != height)
    throw_usage("offscreen rendering unavailable: MuJoCo made no " + size + " offscreen buffer");
}

OffscreenRenderer::~OffscreenRenderer() = default;

int OffscreenRenderer::width() const { return impl_->width; }
int OffscreenRenderer::height() const { return impl_->height; }

std::vector<unsigned char> OffscreenRenderer::render_rgb(const mjData* d) {
  Impl& r = *impl_;
  const std::string why = r.gl.make_current();
  if (!why.empty()) throw Error(ErrorKind::kInternal, "offscreen renderer: " + why);
  mjl().mjr_setBuffer(mjFB_OFFSCREEN, &r.render);
  // mjv_updateScene takes a non-const mjData for its scratch stack, which it restores.
  mjl().mjv_updateScene(r.model, const_cast<mjData*>(d), &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);
  const mjrRect viewport = {0, 0, r.width, r.height};
  mjl().mjr_render(viewport, &r.scene, &r.render);
  mjl().mjr_readPixels(r.rgb.data(), nullptr, viewport, &r.render);
  // GL's rows run bottom-up; an image's top-down.
  const std::size_t row = static_cast<std::size_t>(r.width) * 3;
  std::vector<unsigned char> image(r.rgb.size());
  for (int y = 0; y < r.height; ++y)
    std::copy_n(r.rgb.begin() + static_cast<std::ptrdiff_t>(row * static_cast<std::size_t>(r.height - 1 - y)), row,
                image.begin() + static_cast<std::ptrdiff_t>(row * static_cast<std::size_t>(y)));
  return image;
}

void OffscreenRenderer::write_png(const mjData* d, const std::string& path) {
  const std::vector<unsigned char> image = render_rgb(d);
  const detail::LodepngLibrary& png_lib = lodepng();
  unsigned char* encoded = nullptr;
  std::size_t size = 0;
  const unsigned code = png_lib.encode24(&encoded, &size, image.data(), static_cast<unsigned>(impl_->width),
                                         static_cast<unsigned>(impl_->height));
  const std::unique_ptr<unsigned char, decltype(&std::free)> png(encoded, &std::free);  // lodepng allocates with malloc
  if (code != 0) throw Error(ErrorKind::kInternal, "cannot encode " + path + ": " + png_lib.error_text(code));
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) throw Error(ErrorKind::kIo, "cannot write " + path + ": " + std::strerror(errno));
  const bool written = std::fwrite(png.get(), 1, size, file) == size;
  const int write_errno = errno;
  if (std::fclose(file) != 0 || !written)
    throw Error(ErrorKind::kIo, "cannot write " + path + ": " + std::strerror(written ? errno : write_errno));
}

}  // namespace contrail
