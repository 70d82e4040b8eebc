#include "domains/tabletop/tabletop_picture.h"

#include <gtest/gtest.h>

#include "common/check.h"
#include "domains/tabletop/tabletop_domain.h"

namespace cred {
namespace {

int CountPixelsNear(const RgbImage& image, int r, int g, int b, int tolerance) {
  int count = 0;
  for (size_t i = 0; i + 2 < image.pixels.size(); i += 3)
    if (std::abs(image.pixels[i] - r) <= tolerance && std::abs(image.pixels[i + 1] - g) <= tolerance &&
        std::abs(image.pixels[i + 2] - b) <= tolerance)
      ++count;
  return count;
}

TEST(TabletopPicture, ShowsTheSceneWithBothPaths) {
  std::string why;
  if (!OffscreenRenderer::Available(&why)) GTEST_SKIP() << "no EGL here: " << why;
  const TabletopDomain domain{TabletopDomain::Options{}};
  const auto env = domain.MakeEnvironment(domain.default_theta());
  const Trajectory a = domain.Plan(*env, domain.user_study_weights());
  Eigen::VectorXd neutral = Eigen::VectorXd::Zero(4);
  neutral[3] = -1.0;
  const Trajectory b = domain.Plan(*env, neutral);
  TabletopPictureOptions options;
  options.camera.width = 320;
  options.camera.height = 240;
  options.camera.samples = 0;
  const RgbImage only_scene = RenderTabletopPicture(domain.SceneOf(*env), {}, options);
  const RgbImage picture = RenderTabletopPicture(domain.SceneOf(*env), {&a, &b}, options);
  ASSERT_EQ(picture.width, 320);
  ASSERT_EQ(picture.height, 240);
  // The paths' colours appear only when the paths are drawn (lit, so near,
  // not equal to, the pure colours).
  const int blue = CountPixelsNear(picture, 31, 94, 214, 60);
  const int magenta = CountPixelsNear(picture, 217, 26, 191, 60);
  EXPECT_GT(blue, 20);
  EXPECT_GT(magenta, 20);
  EXPECT_LT(CountPixelsNear(only_scene, 217, 26, 191, 60), magenta / 4);
  EXPECT_FALSE(EncodePng(picture).empty());
}

TEST(TabletopPicture, RejectsWhatIsNotATabletopTrajectory) {
  const TabletopScene scene(TabletopLayout{{0, 1, 2, 3, 4, 5, 6}});
  Trajectory t;
  t.states = {1, 2};
  EXPECT_THROW(RenderTabletopPicture(scene, {&t}), InvalidArgument);
  EXPECT_THROW(RenderTabletopPicture(scene, {&t, &t, &t}), InvalidArgument);
}

}  // namespace
}  // namespace cred
