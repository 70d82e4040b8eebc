#include "domains/tabletop/tabletop_picture.h"

#include <mujoco/mujoco.h>

#include "common/check.h"

namespace cred {
namespace {

std::vector<Eigen::Vector3d> JointPath(const Trajectory& t) {
  CRED_CHECK_ARG(!t.states.empty() && t.states.size() % 3 == 0,
                 "a tabletop trajectory has 3 joint values per waypoint, got " << t.states.size() << " states");
  std::vector<Eigen::Vector3d> q;
  for (size_t i = 0; i < t.states.size(); i += 3)
    q.emplace_back(t.states[i] * 1e-6, t.states[i + 1] * 1e-6, t.states[i + 2] * 1e-6);
  return q;
}

}  // namespace

RgbImage RenderTabletopPicture(const TabletopScene& scene, const std::vector<const Trajectory*>& trajectories,
                               const TabletopPictureOptions& options) {
  CRED_CHECK_ARG(trajectories.size() <= 2, "at most two trajectories (A and B), got " << trajectories.size());
  const Eigen::Vector4f colours[2] = {{0.12f, 0.37f, 0.84f, 1.0f}, {0.85f, 0.1f, 0.75f, 1.0f}};
  TabletopScene::DataPtr data = scene.MakeData();
  std::vector<OffscreenRenderer::Polyline> paths;
  Eigen::Vector3d pose = scene.start_q();
  bool posed = false;
  for (size_t k = 0; k < trajectories.size(); ++k) {
    if (trajectories[k] == nullptr) continue;  // a slot left out
    const std::vector<Eigen::Vector3d> q = JointPath(*trajectories[k]);
    OffscreenRenderer::Polyline line;
    for (const Eigen::Vector3d& qi : q) line.points.push_back(scene.CupPosition(data.get(), qi));
    line.rgba = colours[k];
    if (line.points.size() >= 2) paths.push_back(line);
    if (!posed && !q.empty()) {
      pose = q[q.size() / 2];
      posed = true;
    }
  }
  // The arm where it is halfway along the first path, its geoms' poses up to date.
  scene.CupPosition(data.get(), pose);
  mj_forward(scene.model(), data.get());
  OffscreenRenderer renderer(scene.model(), options.camera);
  return renderer.Render(data.get(), paths);
}

}  // namespace cred
