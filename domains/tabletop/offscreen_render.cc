#include "domains/tabletop/offscreen_render.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "common/check.h"

namespace cred {

namespace {

std::string EglErrorName(EGLint code) {
  static const char* const kNames[] = {
      "EGL_SUCCESS",       "EGL_NOT_INITIALIZED", "EGL_BAD_ACCESS",        "EGL_BAD_ALLOC",
      "EGL_BAD_ATTRIBUTE", "EGL_BAD_CONFIG",      "EGL_BAD_CONTEXT",       "EGL_BAD_CURRENT_SURFACE",
      "EGL_BAD_DISPLAY",   "EGL_BAD_MATCH",       "EGL_BAD_NATIVE_PIXMAP", "EGL_BAD_NATIVE_WINDOW",
      "EGL_BAD_PARAMETER", "EGL_BAD_SURFACE",     "EGL_CONTEXT_LOST"};
  char hex[16];
  std::snprintf(hex, sizeof(hex), "0x%04X", static_cast<unsigned>(code));
  const EGLint index = code - EGL_SUCCESS;
  if (index >= 0 && index < static_cast<EGLint>(sizeof(kNames) / sizeof(kNames[0])))
    return std::string(kNames[index]) + " (" + hex + ")";
  return hex;
}

[[noreturn]] void ThrowEgl(const std::string& what) {
  throw std::runtime_error("EGL: " + what + " failed: " + EglErrorName(eglGetError()));
}

bool HasExtension(const char* list, const std::string& name) {
  if (list == nullptr) return false;
  std::istringstream words(list);
  std::string word;
  while (words >> word)
    if (word == name) return true;
  return false;
}

// One EGL display per process, shared by every renderer: eglTerminate acts
// on the display, not on one renderer's objects, so it runs when the last
// user lets go.
class SharedDisplay {
 public:
  static EGLDisplay Acquire() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (users_ == 0) display_ = Open();
    ++users_;
    return display_;
  }
  static void Release() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (--users_ == 0) {
      eglTerminate(display_);
      display_ = EGL_NO_DISPLAY;
    }
  }

 private:
  // Mesa's surfaceless platform needs no X server or GPU device; the default
  // display is the fallback for EGL implementations without it.
  static EGLDisplay Open() {
    std::string surfaceless_error;
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (HasExtension(client, "EGL_EXT_platform_base") && HasExtension(client, "EGL_MESA_platform_surfaceless")) {
      const auto get_platform_display =
          reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
      if (get_platform_display != nullptr) {
        EGLDisplay display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        EGLint major = 0, minor = 0;
        if (display != EGL_NO_DISPLAY && eglInitialize(display, &major, &minor) == EGL_TRUE) return display;
        surfaceless_error = " (the surfaceless platform failed first: " + EglErrorName(eglGetError()) + ")";
      }
    }
    EGLDisplay display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (display == EGL_NO_DISPLAY)
      throw std::runtime_error("EGL: no display: eglGetDisplay(EGL_DEFAULT_DISPLAY) returned EGL_NO_DISPLAY" +
                               surfaceless_error);
    EGLint major = 0, minor = 0;
    if (eglInitialize(display, &major, &minor) != EGL_TRUE)
      throw std::runtime_error("EGL: eglInitialize of the default display failed: " + EglErrorName(eglGetError()) +
                               surfaceless_error);
    return display;
  }

  static std::mutex mutex_;
  static EGLDisplay display_;
  static int users_;
};
std::mutex SharedDisplay::mutex_;
EGLDisplay SharedDisplay::display_ = EGL_NO_DISPLAY;
int SharedDisplay::users_ = 0;

// A desktop OpenGL (compatibility profile, as MuJoCo's fixed-function
// renderer needs) context without any surface: MuJoCo draws into its own
// framebuffer object.
EGLContext CreateContext(EGLDisplay display) {
  if (!HasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context"))
    throw std::runtime_error("EGL: the display lacks EGL_KHR_surfaceless_context (needed to render without a surface)");
  const EGLint config_attributes[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                                      EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8,
                                      EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                      EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  if (eglChooseConfig(display, config_attributes, &config, 1, &configs) != EGL_TRUE) ThrowEgl("eglChooseConfig");
  if (configs < 1) throw std::runtime_error("EGL: no RGBA8 / depth-24 / stencil-8 config renders desktop OpenGL");
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) ThrowEgl("eglBindAPI(EGL_OPENGL_API)");
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) ThrowEgl("eglCreateContext");
  return context;
}

void MakeCurrentOrThrow(EGLDisplay display, EGLContext context) {
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) ThrowEgl("eglBindAPI(EGL_OPENGL_API)");
  if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE) ThrowEgl("eglMakeCurrent");
}

using GetStringFn = const GLubyte* (*)(GLenum);
using GetErrorFn = GLenum (*)();

std::string GlString(GetStringFn get_string, GLenum name) {
  const GLubyte* s = get_string(name);
  return s == nullptr ? std::string() : reinterpret_cast<const char*>(s);
}

// What MuJoCo's mjr_makeContext requires, checked first so that a machine
// without it gets an exception instead of MuJoCo's error exit. Returns
// GL_RENDERER.
std::string CheckOpenGl() {
  const auto get_string = reinterpret_cast<GetStringFn>(eglGetProcAddress("glGetString"));
  if (get_string == nullptr) throw std::runtime_error("OpenGL: glGetString is not available through EGL");
  const std::string version = GlString(get_string, GL_VERSION);
  int major = 0, minor = 0;
  if (std::sscanf(version.c_str(), "%d.%d", &major, &minor) != 2 || major * 10 + minor < 15)
    throw std::runtime_error("OpenGL: version 1.5 or later is needed, the context has '" + version + "'");
  const std::string extensions = GlString(get_string, GL_EXTENSIONS);
  for (const char* needed : {"GL_ARB_framebuffer_object", "GL_ARB_vertex_buffer_object"})
    if (!HasExtension(extensions.c_str(), needed))
      throw std::runtime_error(std::string("OpenGL: the context (") + version + ") lacks " + needed);
  return GlString(get_string, GL_RENDERER);
}

// mju_error exits the process unless a handler is installed. Around the calls
// that can fail for reasons of the machine (the offscreen framebuffer), a
// handler throws instead; MuJoCo is built with unwind tables, so the exception
// passes through its frames.
class ThrowingMujocoErrors {
 public:
  ThrowingMujocoErrors() : lock_(mutex_), previous_(mju_user_error) { mju_user_error = &Throw; }
  ~ThrowingMujocoErrors() { mju_user_error = previous_; }

 private:
  static void Throw(const char* message) { throw std::runtime_error(std::string("MuJoCo: ") + message); }
  static std::mutex mutex_;
  std::lock_guard<std::mutex> lock_;
  void (*previous_)(const char*);
};
std::mutex ThrowingMujocoErrors::mutex_;

void CheckPolyline(const OffscreenRenderer::Polyline& line, size_t index) {
  CRED_CHECK_ARG(line.points.size() >= 2,
                 "polyline " << index << " has " << line.points.size() << " points; at least two are needed");
  for (const Eigen::Vector3d& p : line.points)
    CRED_CHECK_ARG(p.allFinite(), "polyline " << index << " has a non-finite point");
  CRED_CHECK_ARG(std::isfinite(line.radius) && line.radius > 0.0,
                 "polyline " << index << " radius = " << line.radius << " must be positive");
  CRED_CHECK_ARG(line.rgba.allFinite() && line.rgba.minCoeff() >= 0.0f && line.rgba.maxCoeff() <= 1.0f,
                 "polyline " << index << " rgba (" << line.rgba.transpose() << ") must lie in [0, 1]");
}

}  // namespace

std::string EncodePng(const RgbImage& image) {
  CRED_CHECK_ARG(image.width > 0 && image.height > 0,
                 "image size " << image.width << " x " << image.height << " must be positive");
  CRED_CHECK_ARG(image.pixels.size() == static_cast<size_t>(image.width) * image.height * 3,
                 image.pixels.size() << " bytes for a " << image.width << " x " << image.height
                                     << " RGB image (" << static_cast<size_t>(image.width) * image.height * 3
                                     << " expected)");
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  const png_int_32 stride = image.width * 3;
  // The first call measures, the second writes.
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.pixels.data(), stride, nullptr))
    throw std::runtime_error(std::string("libpng: ") + png.message);
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&png, &bytes[0], &size, 0, image.pixels.data(), stride, nullptr))
    throw std::runtime_error(std::string("libpng: ") + png.message);
  bytes.resize(size);
  return bytes;
}

void WritePng(const RgbImage& image, const std::string& path) {
  const std::string bytes = EncodePng(image);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write the PNG file '" + path + "'");
}

struct OffscreenRenderer::Egl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  ~Egl() {
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    if (display != EGL_NO_DISPLAY) SharedDisplay::Release();
  }
};

bool OffscreenRenderer::Available(std::string* why) {
  static std::once_flag once;
  static std::string failure;
  std::call_once(once, [] {
    try {
      Egl egl;
      egl.display = SharedDisplay::Acquire();
      egl.context = CreateContext(egl.display);
      MakeCurrentOrThrow(egl.display, egl.context);
      try {
        CheckOpenGl();
      } catch (...) {
        eglMakeCurrent(egl.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        throw;
      }
      eglMakeCurrent(egl.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    } catch (const std::exception& e) {
      failure = e.what();
      if (failure.empty()) failure = "unknown error";
    }
  });
  if (why != nullptr) *why = failure;
  return failure.empty();
}

OffscreenRenderer::OffscreenRenderer(const mjModel* model, const Options& options)
    : model_(model), options_(options), egl_(new Egl) {
  CRED_CHECK_ARG(model != nullptr, "the model is null");
  CRED_CHECK_ARG(options.width >= 1 && options.width <= 8192 && options.height >= 1 && options.height <= 8192,
                 "image size " << options.width << " x " << options.height << " must be in [1, 8192]");
  CRED_CHECK_ARG(options.samples >= 0 && options.samples <= 16, "samples = " << options.samples << " not in [0, 16]");
  CRED_CHECK_ARG(options.lookat.allFinite() && std::isfinite(options.azimuth) && std::isfinite(options.elevation),
                 "the camera's lookat, azimuth and elevation must be finite");
  CRED_CHECK_ARG(std::isfinite(options.distance) && options.distance > 0.0,
                 "camera distance = " << options.distance << " must be positive");
  mjv_defaultScene(&scene_);
  mjv_defaultCamera(&camera_);
  mjv_defaultOption(&option_);
  mjv_defaultPerturb(&perturb_);
  mjr_defaultContext(&context_);
  camera_.type = mjCAMERA_FREE;
  for (int i = 0; i < 3; ++i) camera_.lookat[i] = options.lookat[i];
  camera_.distance = options.distance;
  camera_.azimuth = options.azimuth;
  camera_.elevation = options.elevation;

  egl_->display = SharedDisplay::Acquire();
  egl_->context = CreateContext(egl_->display);
  MakeCurrentOrThrow(egl_->display, egl_->context);
  try {
    gl_renderer_ = CheckOpenGl();
    // The offscreen buffer's size and multisampling come from the model; a
    // copy carries ours so the caller's model stays untouched.
    mjModel* sized = mj_copyModel(nullptr, model);
    if (sized == nullptr) throw std::runtime_error("MuJoCo: could not copy the model");
    sized->vis.global.offwidth = options.width;
    sized->vis.global.offheight = options.height;
    sized->vis.quality.offsamples = options.samples;
    try {
      ThrowingMujocoErrors throwing;
      mjr_makeContext(sized, &context_, mjFONTSCALE_100);
      mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    } catch (...) {
      mj_deleteModel(sized);
      throw;
    }
    mj_deleteModel(sized);
    if (context_.currentBuffer != mjFB_OFFSCREEN)
      throw std::runtime_error("MuJoCo: the offscreen framebuffer could not be selected");
    if (context_.offWidth < options.width || context_.offHeight < options.height)
      throw std::runtime_error("MuJoCo: the offscreen framebuffer is " + std::to_string(context_.offWidth) + " x " +
                               std::to_string(context_.offHeight) + ", smaller than the requested image");
    mjv_makeScene(model, &scene_, model->ngeom + 1000);
  } catch (...) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    Release();
    throw;
  }
  Release();
}

OffscreenRenderer::OffscreenRenderer(const mjModel* model) : OffscreenRenderer(model, Options()) {}

OffscreenRenderer::~OffscreenRenderer() {
  // MuJoCo's GL objects belong to the context: free them while it is current.
  if (eglMakeCurrent(egl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_->context) == EGL_TRUE) {
    mjr_freeContext(&context_);
    Release();
  }
  mjv_freeScene(&scene_);
}

void OffscreenRenderer::MakeCurrent() { MakeCurrentOrThrow(egl_->display, egl_->context); }

void OffscreenRenderer::Release() {
  eglMakeCurrent(egl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

RgbImage OffscreenRenderer::Render(mjData* data, const std::vector<Polyline>& polylines) {
  CRED_CHECK_ARG(data != nullptr, "the data is null");
  size_t segments = 0;
  for (size_t i = 0; i < polylines.size(); ++i) {
    CheckPolyline(polylines[i], i);
    segments += polylines[i].points.size() - 1;
  }
  mjv_updateScene(model_, data, &option_, &perturb_, &camera_, mjCAT_ALL, &scene_);
  // The scene grows when the model's geoms, decorations and paths do not fit.
  if (scene_.ngeom == scene_.maxgeom || scene_.ngeom + segments > static_cast<size_t>(scene_.maxgeom)) {
    const int needed = 2 * scene_.maxgeom + static_cast<int>(segments);
    mjv_freeScene(&scene_);
    mjv_makeScene(model_, &scene_, needed);
    mjv_updateScene(model_, data, &option_, &perturb_, &camera_, mjCAT_ALL, &scene_);
    if (scene_.ngeom + segments > static_cast<size_t>(scene_.maxgeom))
      throw std::runtime_error("MuJoCo: the scene has room for " + std::to_string(scene_.maxgeom) +
                               " geoms, " + std::to_string(scene_.ngeom + segments) + " are needed");
  }
  for (const Polyline& line : polylines) {
    const float rgba[4] = {line.rgba[0], line.rgba[1], line.rgba[2], line.rgba[3]};
    for (size_t k = 1; k < line.points.size(); ++k) {
      const Eigen::Vector3d& a = line.points[k - 1];
      const Eigen::Vector3d& b = line.points[k];
      if ((b - a).norm() < 1e-9) continue;  // a zero-length connector has no direction
      mjvGeom* geom = &scene_.geoms[scene_.ngeom++];
      mjv_initGeom(geom, mjGEOM_CAPSULE, nullptr, nullptr, nullptr, rgba);
      mjv_makeConnector(geom, mjGEOM_CAPSULE, line.radius, a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
      // Partly self-lit so the path keeps its colour in shadow.
      geom->emission = 0.4f;
      geom->category = mjCAT_DECOR;
    }
  }

  MakeCurrent();
  RgbImage image;
  image.width = options_.width;
  image.height = options_.height;
  image.pixels.resize(static_cast<size_t>(image.width) * image.height * 3);
  GLenum gl_error = GL_NO_ERROR;
  {
    const mjrRect viewport = {0, 0, options_.width, options_.height};
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    mjr_render(viewport, &scene_, &context_);
    std::vector<uint8_t> bottom_up(image.pixels.size());
    mjr_readPixels(bottom_up.data(), nullptr, viewport, &context_);
    gl_error = static_cast<GLenum>(mjr_getError());
    // OpenGL's rows run bottom to top; images run top to bottom.
    const size_t row = static_cast<size_t>(image.width) * 3;
    for (int y = 0; y < image.height; ++y)
      std::memcpy(&image.pixels[y * row], &bottom_up[(image.height - 1 - y) * row], row);
  }
  Release();
  if (gl_error != GL_NO_ERROR) {
    char hex[16];
    std::snprintf(hex, sizeof(hex), "0x%04X", gl_error);
    throw std::runtime_error(std::string("OpenGL: rendering failed with error ") + hex);
  }
  return image;
}

}  // namespace cred
