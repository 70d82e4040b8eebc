// What a tabletop picture costs: the SVG, and the MuJoCo offscreen render
// (software rasteriser when Mesa has no GPU) with two 41-point paths, alone
// and with the PNG encoding; making the renderer (EGL and MuJoCo contexts)
// and its first frame are not timed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "domains/tabletop/offscreen_render.h"
#include "domains/tabletop/tabletop_scene.h"
#include "domains/tabletop/tabletop_svg.h"

namespace cred {
namespace {

// Two paths from start to goal: straight, and bowed towards the robot.
std::vector<std::vector<Eigen::Vector3d>> Paths() {
  const Eigen::Vector3d start = TabletopScene::StartCup(), goal = TabletopScene::GoalCup();
  std::vector<std::vector<Eigen::Vector3d>> paths(2);
  for (int i = 0; i <= 40; ++i) {
    const double t = i / 40.0, bow = std::sin(3.14159265358979 * t);
    const Eigen::Vector3d p = (1 - t) * start + t * goal;
    paths[0].push_back(p);
    paths[1].push_back(p + Eigen::Vector3d(0.0, -0.45 * bow, 0.1 * bow));
  }
  return paths;
}

void BM_TabletopSvg(benchmark::State& state) {
  const TabletopScene scene(RandomLayout(7));
  using D = TabletopDimensions;
  TabletopDrawing drawing;
  drawing.table_min = Eigen::Vector2d(D::kTableXMin, D::kTableYMin);
  drawing.table_max = Eigen::Vector2d(D::kTableXMax, D::kTableYMax);
  drawing.grid_min = Eigen::Vector2d(D::kGridX0, D::kGridY0);
  drawing.grid_max = drawing.grid_min + Eigen::Vector2d::Constant(4 * D::kCell);
  for (const TabletopPlacedObject& o : scene.objects())
    drawing.objects.push_back({TabletopObjectNames()[o.object], "group", o.footprint_centre, o.footprint_half,
                               TabletopObjectDrawShape(static_cast<TabletopObject>(o.object))});
  for (const auto& path : Paths()) {
    drawing.paths.emplace_back();
    for (const Eigen::Vector3d& p : path) drawing.paths.back().push_back(p.head<2>());
  }
  for (auto _ : state) benchmark::DoNotOptimize(DrawTabletopSvg(drawing));
}
BENCHMARK(BM_TabletopSvg)->Unit(benchmark::kMicrosecond);

void BM_OffscreenRender(benchmark::State& state) {
  std::string why;
  if (!OffscreenRenderer::Available(&why)) {
    state.SkipWithError(why.c_str());
    return;
  }
  const TabletopScene scene(RandomLayout(7));
  TabletopScene::DataPtr data = scene.MakeData();
  scene.CupPosition(data.get(), scene.start_q());
  OffscreenRenderer::Options options;
  options.width = static_cast<int>(state.range(0));
  options.height = options.width * 3 / 4;
  options.lookat = Eigen::Vector3d(0.0, 0.8, 0.0);
  options.distance = 2.6;
  options.elevation = -50.0;
  OffscreenRenderer renderer(scene.model(), options);
  std::vector<OffscreenRenderer::Polyline> lines(2);
  const auto paths = Paths();
  lines[0].points = paths[0];
  lines[1].points = paths[1];
  lines[1].rgba = Eigen::Vector4f(0.84f, 0.12f, 0.61f, 1.0f);
  const bool png = state.range(1) != 0;
  renderer.Render(data.get(), lines);  // the first frame also compiles Mesa's shaders
  for (auto _ : state) {
    const RgbImage image = renderer.Render(data.get(), lines);
    if (png) benchmark::DoNotOptimize(EncodePng(image));
  }
  state.SetLabel(renderer.gl_renderer() + (png ? ", with PNG" : ""));
}
BENCHMARK(BM_OffscreenRender)
    ->Args({400, 0})
    ->Args({800, 0})
    ->Args({800, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
