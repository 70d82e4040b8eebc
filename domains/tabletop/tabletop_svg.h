#pragma once
// A top-down SVG of the tabletop (DESIGN.md §6): the table, the 4 × 4 grid,
// the seven objects coloured by group and labelled, the robot's base, and up to
// two cup paths (A and B) — the picture a person compares when answering a
// query. Knows nothing about MuJoCo: it draws what it is given.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace cred {

struct TabletopDrawing {
  struct Object {
    std::string name;   // the label; underscores are drawn as spaces
    std::string group;  // e.g. "fruit", "accessories", "electronics": one colour each
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();     // metres, world frame
    Eigen::Vector2d half_size = Eigen::Vector2d::Zero();  // half extents along world x and y
    std::string shape = "box";  // "box", "cylinder", "sphere" or "ellipsoid"
  };
  // World frame, metres, z up. The picture is turned by a multiple of 90° so
  // that the robot's base is at the bottom: its left is the picture's left.
  Eigen::Vector2d table_min = Eigen::Vector2d::Zero(), table_max = Eigen::Vector2d::Zero();
  Eigen::Vector2d grid_min = Eigen::Vector2d::Zero(), grid_max = Eigen::Vector2d::Zero();
  Eigen::Vector2d robot_base = Eigen::Vector2d::Zero();
  std::vector<Object> objects;
  std::vector<std::vector<Eigen::Vector2d>> paths;  // 0, 1 or 2 cup paths: A then B
  std::string caption;                               // optional, e.g. θ or the features
  double width_px = 720.0;
};

// A standalone SVG document. Path A is blue and solid, B magenta and dashed
// (narrower, on top), both with arrowheads; start and goal markers at the
// paths' ends; a legend of the groups, the paths, start, goal and robot.
// Element ids: "table", "grid", "objects" (one <g class="object"> per object
// with data-name and data-group), "robot", "trajectory-A", "trajectory-B",
// "labels" (one <text data-name> per object, over the paths), "start", "goal",
// "legend", "caption".
// Throws InvalidArgument for more than two paths, a path of fewer than two
// points, non-finite coordinates, an empty table or grid extent, a negative
// half size, an unknown shape, or an object without a name or group.
std::string DrawTabletopSvg(const TabletopDrawing& drawing);

}  // namespace cred
