#pragma once
// The picture a person is shown for a tabletop query: the MuJoCo scene of the
// environment rendered offscreen (EGL, offscreen_render.h) with the cup's 3-D
// paths of trajectories A (blue) and B (magenta) drawn over it, the arm posed
// halfway along the first (a null trajectory leaves its slot out).

#include <vector>

#include "common/domain.h"
#include "domains/tabletop/offscreen_render.h"
#include "domains/tabletop/tabletop_scene.h"

namespace cred {

struct TabletopPictureOptions {
  OffscreenRenderer::Options camera = DefaultCamera();
  // From behind the robot's base, looking over the table.
  static OffscreenRenderer::Options DefaultCamera() {
    OffscreenRenderer::Options o;
    o.lookat = Eigen::Vector3d(0.0, 0.8, 0.0);
    o.distance = 2.6;
    o.elevation = -50.0;
    o.azimuth = 90.0;
    return o;
  }
};

// Up to two trajectories of a TabletopDomain (their states: 3 joint values
// per waypoint, round(q · 10⁶)). Throws InvalidArgument on more than two
// trajectories or states that are not whole waypoints, std::runtime_error when
// EGL is not usable (OffscreenRenderer::Available says why).
RgbImage RenderTabletopPicture(const TabletopScene& scene, const std::vector<const Trajectory*>& trajectories,
                               const TabletopPictureOptions& options = {});

}  // namespace cred
