#pragma once
// Headless MuJoCo pictures (DESIGN.md §6): an EGL context on Mesa's
// surfaceless platform (no X server, no window), MuJoCo's renderer drawing
// into its offscreen framebuffer, 3-D polylines (the cup paths) added as
// capsules, and the frame written as PNG — the picture a person is shown.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cred {

// An 8-bit RGB picture, rows top to bottom.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // width · height · 3 bytes
};

// PNG bytes of the image. Throws InvalidArgument when the pixel count does
// not match width · height or the size is not positive.
std::string EncodePng(const RgbImage& image);
// Writes EncodePng(image) to path; throws std::runtime_error naming the path
// when it cannot be written.
void WritePng(const RgbImage& image, const std::string& path);

class OffscreenRenderer {
 public:
  struct Options {
    int width = 800;   // pixels, in [1, 8192]
    int height = 600;  // pixels, in [1, 8192]
    int samples = 4;   // multisamples of the offscreen buffer, in [0, 16]
    // The free camera: it looks at `lookat` from `distance` metres, turned
    // `azimuth` degrees about z (0 looks along +x) and `elevation` degrees
    // (negative looks down).
    Eigen::Vector3d lookat = Eigen::Vector3d::Zero();
    double distance = 2.0;
    double azimuth = 90.0;
    double elevation = -45.0;
  };

  // A 3-D path drawn as capsules between consecutive points.
  struct Polyline {
    std::vector<Eigen::Vector3d> points;  // world frame, metres; at least two
    Eigen::Vector4f rgba{0.12f, 0.37f, 0.84f, 1.0f};  // each channel in [0, 1]
    double radius = 0.01;                             // metres, > 0
  };

  // Whether an EGL context with desktop OpenGL can be made here (the answer
  // is computed once per process). When not, `why` (if given) says what
  // failed, with the EGL error code.
  static bool Available(std::string* why = nullptr);

  // Makes the EGL context and MuJoCo's rendering context for `model`, which
  // must outlive the renderer. Throws InvalidArgument for a null model or
  // options out of range and std::runtime_error (with the EGL error code)
  // when EGL or OpenGL is not usable.
  OffscreenRenderer(const mjModel* model, const Options& options);
  explicit OffscreenRenderer(const mjModel* model);  // default Options
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // The scene in `data` (a state of the model; kinematics are assumed up to
  // date, e.g. after mj_forward) with the polylines on top. One thread at a
  // time per renderer; the context is released again before returning.
  // Throws InvalidArgument for a null data or a bad polyline, and
  // std::runtime_error when EGL or OpenGL reports an error.
  RgbImage Render(mjData* data, const std::vector<Polyline>& polylines = {});

  const Options& options() const { return options_; }
  // GL_RENDERER of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& gl_renderer() const { return gl_renderer_; }

 private:
  struct Egl;
  void MakeCurrent();
  void Release();

  const mjModel* model_;
  Options options_;
  std::unique_ptr<Egl> egl_;
  std::string gl_renderer_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjvPerturb perturb_;
  mjrContext context_;
};

}  // namespace cred
