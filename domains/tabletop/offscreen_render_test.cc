#include "domains/tabletop/offscreen_render.h"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>

#include "common/check.h"
#include "common/testing/temp_dir.h"

namespace cred {
namespace {

// A grey floor, a green box and a light; the statistic fixes the far plane.
constexpr char kSceneXml[] = R"(
<mujoco>
  <statistic center="0 0 0.1" extent="2"/>
  <visual><headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="3 3 0.1" rgba="0.7 0.7 0.7 1"/>
    <body pos="0.25 0.2 0.1">
      <geom name="box" type="box" size="0.1 0.1 0.1" rgba="0.1 0.7 0.2 1"/>
    </body>
  </worldbody>
</mujoco>)";

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// Loads the scene from memory through MuJoCo's virtual file system.
std::unique_ptr<mjModel, ModelDeleter> LoadScene() {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB: too big for the stack
  mj_defaultVFS(vfs.get());
  const int size = static_cast<int>(std::strlen(kSceneXml));
  if (mj_makeEmptyFileVFS(vfs.get(), "scene.xml", size) != 0) throw std::runtime_error("VFS full");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "scene.xml")], kSceneXml, size);
  char error[1000] = "";
  mjModel* model = mj_loadXML("scene.xml", vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (model == nullptr) throw std::runtime_error(std::string("mj_loadXML: ") + error);
  return std::unique_ptr<mjModel, ModelDeleter>(model);
}

// Decodes with libpng's reader, independently of EncodePng's writer path.
RgbImage DecodePng(const std::string& bytes) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size()))
    throw std::runtime_error(std::string("libpng: ") + png.message);
  png.format = PNG_FORMAT_RGB;
  RgbImage image;
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  image.pixels.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image.pixels.data(), 0, nullptr))
    throw std::runtime_error(std::string("libpng: ") + png.message);
  return image;
}

// Pixels that are clearly red: the polyline's colour, absent from the scene.
int RedPixels(const RgbImage& image) {
  int count = 0;
  for (size_t i = 0; i + 2 < image.pixels.size(); i += 3)
    count += image.pixels[i] > 150 && image.pixels[i + 1] < 90 && image.pixels[i + 2] < 90;
  return count;
}

double MeanBrightness(const RgbImage& image, int first_row, int rows) {
  double sum = 0.0;
  const size_t row = static_cast<size_t>(image.width) * 3;
  for (int y = first_row; y < first_row + rows; ++y)
    for (size_t i = 0; i < row; ++i) sum += image.pixels[y * row + i];
  return sum / (rows * row);
}

OffscreenRenderer::Options SmallOptions() {
  OffscreenRenderer::Options options;
  options.width = 160;
  options.height = 120;
  options.lookat = Eigen::Vector3d(0.0, 0.0, 0.1);
  options.distance = 1.6;
  options.elevation = -30.0;
  return options;
}

OffscreenRenderer::Polyline RedLine() {
  OffscreenRenderer::Polyline line;
  line.points = {{-0.4, -0.3, 0.25}, {0.0, 0.0, 0.3}, {0.4, -0.2, 0.25}};
  line.rgba = Eigen::Vector4f(1.0f, 0.0f, 0.0f, 1.0f);
  line.radius = 0.02;
  return line;
}

#define SKIP_WITHOUT_EGL()                                                  \
  do {                                                                      \
    std::string why;                                                        \
    if (!OffscreenRenderer::Available(&why)) GTEST_SKIP() << why;     \
  } while (false)

TEST(OffscreenRenderer, RendersTheSceneWithThePolylineAsAPng) {
  SKIP_WITHOUT_EGL();
  const auto model = LoadScene();
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  mj_forward(model.get(), data.get());
  OffscreenRenderer renderer(model.get(), SmallOptions());
  EXPECT_FALSE(renderer.gl_renderer().empty());

  const RgbImage with_line = renderer.Render(data.get(), {RedLine()});
  ASSERT_EQ(with_line.width, 160);
  ASSERT_EQ(with_line.height, 120);
  const RgbImage decoded = DecodePng(EncodePng(with_line));
  ASSERT_EQ(decoded.width, 160);
  ASSERT_EQ(decoded.height, 120);
  EXPECT_EQ(decoded.pixels, with_line.pixels);  // PNG is lossless

  const auto [lo, hi] = std::minmax_element(decoded.pixels.begin(), decoded.pixels.end());
  EXPECT_GT(*hi - *lo, 100) << "the picture is (nearly) uniform";
  EXPECT_GT(RedPixels(decoded), 100) << "the red polyline does not appear";
  // Rows run top to bottom: the camera looks down at the floor, so the
  // bottom of the picture is floor and the top (beyond it) darker.
  EXPECT_GT(MeanBrightness(decoded, decoded.height - 10, 10), MeanBrightness(decoded, 0, 10) + 20.0);

  // The red is the polyline's: without it there is none.
  const RgbImage without = renderer.Render(data.get());
  EXPECT_EQ(RedPixels(without), 0);
  EXPECT_NE(without.pixels, with_line.pixels);
  // Rendering again gives the same picture.
  EXPECT_EQ(renderer.Render(data.get(), {RedLine()}).pixels, with_line.pixels);
}

TEST(OffscreenRenderer, PathsLongerThanTheSceneBufferAreDrawn) {
  SKIP_WITHOUT_EGL();
  const auto model = LoadScene();
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  mj_forward(model.get(), data.get());
  OffscreenRenderer renderer(model.get(), SmallOptions());
  OffscreenRenderer::Polyline line = RedLine();
  line.points.clear();
  for (int i = 0; i <= 1500; ++i)  // more segments than the scene first has room for
    line.points.emplace_back(-0.4 + 0.8 * i / 1500.0, -0.2, 0.25);
  EXPECT_GT(RedPixels(renderer.Render(data.get(), {line})), 50);
}

TEST(OffscreenRenderer, RenderersShareTheDisplay) {
  SKIP_WITHOUT_EGL();
  const auto model = LoadScene();
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  mj_forward(model.get(), data.get());
  auto first = std::make_unique<OffscreenRenderer>(model.get(), SmallOptions());
  OffscreenRenderer::Options wide = SmallOptions();
  wide.width = 200;
  OffscreenRenderer second(model.get(), wide);
  const RgbImage before = second.Render(data.get(), {RedLine()});
  EXPECT_EQ(first->Render(data.get()).width, 160);
  first.reset();  // the other renderer's display and context stay usable
  const RgbImage after = second.Render(data.get(), {RedLine()});
  EXPECT_EQ(after.width, 200);
  EXPECT_EQ(after.pixels, before.pixels);
}

TEST(OffscreenRenderer, RejectsBadInput) {
  EXPECT_THROW(OffscreenRenderer(nullptr), InvalidArgument);  // checked before any EGL call
  const auto model = LoadScene();
  OffscreenRenderer::Options options = SmallOptions();
  options.width = 0;
  EXPECT_THROW(OffscreenRenderer(model.get(), options), InvalidArgument);
  options = SmallOptions();
  options.distance = 0.0;
  EXPECT_THROW(OffscreenRenderer(model.get(), options), InvalidArgument);
  options = SmallOptions();
  options.lookat.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(OffscreenRenderer(model.get(), options), InvalidArgument);

  SKIP_WITHOUT_EGL();
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  OffscreenRenderer renderer(model.get(), SmallOptions());
  EXPECT_THROW(renderer.Render(nullptr), InvalidArgument);
  OffscreenRenderer::Polyline line = RedLine();
  line.points.resize(1);
  EXPECT_THROW(renderer.Render(data.get(), {line}), InvalidArgument);
  line = RedLine();
  line.points[1].z() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(renderer.Render(data.get(), {line}), InvalidArgument);
  line = RedLine();
  line.radius = 0.0;
  EXPECT_THROW(renderer.Render(data.get(), {line}), InvalidArgument);
  line = RedLine();
  line.rgba[2] = 1.5f;
  EXPECT_THROW(renderer.Render(data.get(), {RedLine(), line}), InvalidArgument);
}

TEST(Png, EncodesLosslesslyTopRowFirst) {
  RgbImage image;
  image.width = 7;  // an odd width: rows are not 4-byte aligned
  image.height = 5;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < 3; ++c) image.pixels.push_back(static_cast<uint8_t>(40 * y + 30 * x + c));
  const RgbImage decoded = DecodePng(EncodePng(image));
  EXPECT_EQ(decoded.width, 7);
  EXPECT_EQ(decoded.height, 5);
  EXPECT_EQ(decoded.pixels, image.pixels);

  cred::testing::TempDir dir("cred_png");
  WritePng(image, dir.File("picture.png"));
  std::ifstream in(dir.File("picture.png"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes, EncodePng(image));
  EXPECT_THROW(WritePng(image, dir.File("missing/picture.png")), std::runtime_error);

  image.pixels.pop_back();
  EXPECT_THROW(EncodePng(image), InvalidArgument);
  image.width = 0;
  image.pixels.clear();
  EXPECT_THROW(EncodePng(image), InvalidArgument);
}

}  // namespace
}  // namespace cred
