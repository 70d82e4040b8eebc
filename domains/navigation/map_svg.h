#pragma once
// SVG rendering of a street map with up to two trajectories drawn as arrows
// (A and B). Knows nothing about terrains or OSM: it draws what it is given.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/domain.h"

namespace cred {

struct MapPicture {
  struct Street {
    std::vector<Eigen::Vector2d> points;  // metres, y pointing north
    std::string colour;
  };
  struct LegendEntry {
    std::string label;
    std::string colour;
  };
  std::string title;
  std::vector<Street> streets;
  std::vector<LegendEntry> legend;  // street colours
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  std::vector<const Trajectory*> trajectories;  // 0, 1 or 2: A then B, drawn from their path
  std::string credit;                           // e.g. "© OpenStreetMap contributors"
  double width_px = 900.0;
};

// A standalone SVG document. Trajectory A is blue and solid, B magenta and
// dashed (narrower, on top), each with arrowheads along it, a label at its
// start, and "×n" on every stretch it drives n > 1 times; the trajectories
// drawn appear in the legend (a null one is left out), and a scale bar of a
// round length sits beside it. Throws InvalidArgument for more than two
// trajectories, a picture with no streets, or non-finite coordinates.
std::string RenderMapSvg(const MapPicture& picture);

}  // namespace cred
