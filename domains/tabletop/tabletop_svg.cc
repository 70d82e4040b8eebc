#include "domains/tabletop/tabletop_svg.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "common/check.h"
#include "domains/svg_util.h"

namespace cred {

namespace {

// The user study's groups get fixed colours (none blue or magenta, the
// paths' colours); any other group takes the next colour of the fallback list.
const std::map<std::string, std::string>& KnownGroupColours() {
  static const std::map<std::string, std::string> colours = {
      {"fruit", "#43a047"}, {"accessories", "#ffb300"}, {"electronics", "#e53935"}};
  return colours;
}
constexpr std::array<const char*, 5> kFallbackColours = {"#00897b", "#8d6e63", "#5e35b1", "#c0ca33",
                                                         "#6d4c41"};

using svg::Escape;
using svg::Num;

std::string Label(std::string name) {
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

bool Finite(const Eigen::Vector2d& p) { return p.allFinite(); }

// World (metres, z up) to pixels (y down), turned by quarter_turns · 90°
// counter-clockwise first so the robot ends up at the bottom.
class Frame {
 public:
  Frame(int quarter_turns, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double width_px,
        double margin)
      : turns_(quarter_turns), lo_(lo), hi_(hi), margin_(margin) {
    const Eigen::Vector2d span = (hi - lo).cwiseMax(1e-9);
    scale_ = (width_px - 2 * margin) / span.x();
    width_ = width_px;
    height_ = span.y() * scale_ + 2 * margin;
  }
  // Rotation only, in metres.
  static Eigen::Vector2d Turn(int turns, const Eigen::Vector2d& p) {
    switch (turns & 3) {
      case 1: return {-p.y(), p.x()};
      case 2: return {-p.x(), -p.y()};
      case 3: return {p.y(), -p.x()};
      default: return p;
    }
  }
  Eigen::Vector2d operator()(const Eigen::Vector2d& world) const {
    const Eigen::Vector2d p = Turn(turns_, world);
    return {margin_ + (p.x() - lo_.x()) * scale_, margin_ + (hi_.y() - p.y()) * scale_};
  }
  // Half extents along the picture's axes, in pixels.
  Eigen::Vector2d HalfSize(const Eigen::Vector2d& half) const {
    return ((turns_ & 1) ? Eigen::Vector2d(half.y(), half.x()) : half) * scale_;
  }
  double width() const { return width_; }
  double height() const { return height_; }

 private:
  int turns_;
  Eigen::Vector2d lo_, hi_;
  double margin_, scale_ = 1.0, width_ = 0.0, height_ = 0.0;
};

// The quarter turn that puts the robot's base most directly below the grid.
int QuarterTurnsRobotDown(const TabletopDrawing& d) {
  const Eigen::Vector2d towards_robot = d.robot_base - 0.5 * (d.grid_min + d.grid_max);
  int best = 0;
  double lowest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 4; ++k) {
    const double y = Frame::Turn(k, towards_robot).y();
    if (y < lowest - 1e-12) {
      lowest = y;
      best = k;
    }
  }
  return best;
}

using svg::Arrowheads;
using svg::Points;

// Ends of the paths, one marker per distinct place (paths usually share them).
std::vector<Eigen::Vector2d> DistinctEnds(const TabletopDrawing& d, bool start) {
  std::vector<Eigen::Vector2d> ends;
  for (const auto& path : d.paths) {
    if (path.empty()) continue;  // a slot left out
    const Eigen::Vector2d p = start ? path.front() : path.back();
    if (std::none_of(ends.begin(), ends.end(), [&](const Eigen::Vector2d& q) { return (p - q).norm() < 1e-3; }))
      ends.push_back(p);
  }
  return ends;
}

void CheckDrawing(const TabletopDrawing& d) {
  CRED_CHECK_ARG(d.paths.size() <= 2, "at most two paths (A and B) can be drawn, got " << d.paths.size());
  CRED_CHECK_ARG(std::isfinite(d.width_px) && d.width_px >= 200.0 && d.width_px <= 10000.0,
                 "width_px = " << d.width_px << " must be in [200, 10000]");
  CRED_CHECK_ARG(Finite(d.table_min) && Finite(d.table_max) && Finite(d.grid_min) && Finite(d.grid_max) &&
                     Finite(d.robot_base),
                 "the table, grid and robot base must be finite");
  CRED_CHECK_ARG((d.table_max - d.table_min).minCoeff() > 0.0,
                 "the table extent is empty: min (" << d.table_min.transpose() << ") max ("
                                                    << d.table_max.transpose() << ")");
  CRED_CHECK_ARG((d.grid_max - d.grid_min).minCoeff() > 0.0,
                 "the grid extent is empty: min (" << d.grid_min.transpose() << ") max (" << d.grid_max.transpose()
                                                   << ")");
  static const char* const kShapes[] = {"box", "cylinder", "sphere", "ellipsoid"};
  for (const TabletopDrawing::Object& o : d.objects) {
    CRED_CHECK_ARG(!o.name.empty() && !o.group.empty(), "every object needs a name and a group");
    CRED_CHECK_ARG(Finite(o.centre) && Finite(o.half_size), "object '" << o.name << "' has a non-finite centre or size");
    CRED_CHECK_ARG(o.half_size.minCoeff() >= 0.0, "object '" << o.name << "' has a negative half size");
    CRED_CHECK_ARG(std::find(std::begin(kShapes), std::end(kShapes), o.shape) != std::end(kShapes),
                   "object '" << o.name << "' has unknown shape '" << o.shape
                              << "' (box, cylinder, sphere or ellipsoid)");
  }
  for (size_t i = 0; i < d.paths.size(); ++i) {
    const char* label = svg::kTrajectoryStyles[i].label;
    CRED_CHECK_ARG(d.paths[i].empty() || d.paths[i].size() >= 2,
                   "path " << label << " has " << d.paths[i].size()
                           << " points; at least two are needed (none leaves it out)");
    for (const Eigen::Vector2d& p : d.paths[i])
      CRED_CHECK_ARG(Finite(p), "path " << label << " has a non-finite point");
  }
}

}  // namespace

std::string DrawTabletopSvg(const TabletopDrawing& d) {
  CheckDrawing(d);
  const int turns = QuarterTurnsRobotDown(d);

  // Picture bounds (after the turn): table, robot, objects and paths.
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  auto extend = [&](const Eigen::Vector2d& world) {
    const Eigen::Vector2d p = Frame::Turn(turns, world);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  extend(d.table_min);
  extend(d.table_max);
  extend({d.table_min.x(), d.table_max.y()});
  extend({d.table_max.x(), d.table_min.y()});
  extend(d.robot_base);
  for (const TabletopDrawing::Object& o : d.objects) {
    extend(o.centre - o.half_size);
    extend(o.centre + o.half_size);
  }
  for (const auto& path : d.paths)
    for (const Eigen::Vector2d& p : path) extend(p);
  const Frame frame(turns, lo, hi, d.width_px, 40.0);

  // Groups in order of first appearance.
  std::vector<std::pair<std::string, std::string>> groups;  // name, colour
  auto colour_of = [&](const std::string& group) {
    for (const auto& g : groups)
      if (g.first == group) return g.second;
    const auto known = KnownGroupColours().find(group);
    size_t fallbacks = 0;
    for (const auto& g : groups) fallbacks += KnownGroupColours().count(g.first) == 0;
    groups.emplace_back(group, known != KnownGroupColours().end()
                                   ? known->second
                                   : kFallbackColours[fallbacks % kFallbackColours.size()]);
    return groups.back().second;
  };
  for (const TabletopDrawing::Object& o : d.objects) colour_of(o.group);

  const int drawn = static_cast<int>(
      std::count_if(d.paths.begin(), d.paths.end(), [](const auto& path) { return !path.empty(); }));
  const int legend_rows = static_cast<int>(groups.size()) + drawn + 3;
  const double legend_top = frame.height() + 10.0;
  const double caption_y = legend_top + 20.0 * legend_rows + 10.0;
  const double height = caption_y + (d.caption.empty() ? 0.0 : 24.0);

  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Num(frame.width()) << "\" height=\""
      << Num(height) << "\" viewBox=\"0 0 " << Num(frame.width()) << " " << Num(height)
      << "\" font-family=\"sans-serif\" font-size=\"14\">\n"
      << "<title>tabletop</title>\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";

  auto rect = [&](const Eigen::Vector2d& a_world, const Eigen::Vector2d& b_world) {
    const Eigen::Vector2d a = frame(a_world), b = frame(b_world);
    const Eigen::Vector2d p = a.cwiseMin(b), size = (a - b).cwiseAbs();
    return "x=\"" + Num(p.x()) + "\" y=\"" + Num(p.y()) + "\" width=\"" + Num(size.x()) + "\" height=\"" +
           Num(size.y()) + "\"";
  };
  svg << "<g id=\"table\"><rect " << rect(d.table_min, d.table_max)
      << " rx=\"6\" fill=\"#e3c9a0\" stroke=\"#8d6e63\" stroke-width=\"3\"/></g>\n";

  // The 4 × 4 cells the objects sit in.
  svg << "<g id=\"grid\" stroke=\"#8d6e63\" stroke-width=\"1\" stroke-opacity=\"0.6\" stroke-dasharray=\"4 4\">\n";
  constexpr int kCells = 4;
  for (int i = 0; i <= kCells; ++i) {
    const double t = static_cast<double>(i) / kCells;
    const double x = d.grid_min.x() + t * (d.grid_max.x() - d.grid_min.x());
    const double y = d.grid_min.y() + t * (d.grid_max.y() - d.grid_min.y());
    for (const auto& line : {std::make_pair(Eigen::Vector2d(x, d.grid_min.y()), Eigen::Vector2d(x, d.grid_max.y())),
                             std::make_pair(Eigen::Vector2d(d.grid_min.x(), y), Eigen::Vector2d(d.grid_max.x(), y))}) {
      const Eigen::Vector2d a = frame(line.first), b = frame(line.second);
      svg << "<line x1=\"" << Num(a.x()) << "\" y1=\"" << Num(a.y()) << "\" x2=\"" << Num(b.x()) << "\" y2=\""
          << Num(b.y()) << "\"/>\n";
    }
  }
  svg << "</g>\n";

  svg << "<g id=\"objects\" stroke-width=\"2\">\n";
  for (const TabletopDrawing::Object& o : d.objects) {
    const std::string colour = colour_of(o.group);
    const Eigen::Vector2d c = frame(o.centre), h = frame.HalfSize(o.half_size);
    svg << "<g class=\"object\" data-name=\"" << Escape(o.name) << "\" data-group=\"" << Escape(o.group)
        << "\" fill=\"" << colour << "\" fill-opacity=\"0.85\" stroke=\"#3e2723\">";
    if (o.shape == "box")
      svg << "<rect x=\"" << Num(c.x() - h.x()) << "\" y=\"" << Num(c.y() - h.y()) << "\" width=\""
          << Num(2 * h.x()) << "\" height=\"" << Num(2 * h.y()) << "\" rx=\"3\"/>";
    else
      svg << "<ellipse cx=\"" << Num(c.x()) << "\" cy=\"" << Num(c.y()) << "\" rx=\"" << Num(h.x())
          << "\" ry=\"" << Num(h.y()) << "\"/>";
    svg << "</g>\n";
  }
  svg << "</g>\n";

  const Eigen::Vector2d r = frame(d.robot_base);
  svg << "<g id=\"robot\"><rect x=\"" << Num(r.x() - 14) << "\" y=\"" << Num(r.y() - 14)
      << "\" width=\"28\" height=\"28\" rx=\"5\" fill=\"#455a64\" stroke=\"#ffffff\" stroke-width=\"2\"/>"
      << "<text x=\"" << Num(r.x() + 20) << "\" y=\"" << Num(r.y() + 5)
      << "\" fill=\"#455a64\" font-weight=\"bold\">robot</text></g>\n";

  for (size_t i = 0; i < d.paths.size(); ++i) {
    const svg::TrajectoryStyle& style = svg::kTrajectoryStyles[i];
    if (d.paths[i].empty()) continue;
    std::vector<Eigen::Vector2d> px;
    for (const Eigen::Vector2d& p : d.paths[i]) px.push_back(frame(p));
    svg << "<g id=\"" << style.id << "\">\n"
        << "<polyline fill=\"none\" stroke=\"" << style.colour << "\" stroke-width=\"" << style.width
        << "\" stroke-opacity=\"0.9\" stroke-linecap=\"round\" stroke-linejoin=\"round\"";
    if (*style.dash) svg << " stroke-dasharray=\"" << style.dash << "\"";
    svg << " points=\"" << Points(px) << "\"/>\n" << Arrowheads(px, style.colour, style.width + 2.0);
    // Labels off the start, A above and B below, so both stay legible.
    const double dy = i == 0 ? -12.0 : 24.0;
    svg << "<text x=\"" << Num(px.front().x() + 12.0) << "\" y=\"" << Num(px.front().y() + dy) << "\" fill=\""
        << style.colour << "\" font-weight=\"bold\" font-size=\"18\" stroke=\"#ffffff\" stroke-width=\"3\" "
        << "paint-order=\"stroke\">" << style.label << "</text>\n</g>\n";
  }

  // Labels go over the paths; a white halo keeps them legible there.
  svg << "<g id=\"labels\" text-anchor=\"middle\" fill=\"#212121\" stroke=\"#ffffff\" stroke-width=\"3\" "
         "paint-order=\"stroke\" font-size=\"13\">\n";
  for (const TabletopDrawing::Object& o : d.objects) {
    const Eigen::Vector2d c = frame(o.centre);
    svg << "<text data-name=\"" << Escape(o.name) << "\" x=\"" << Num(c.x()) << "\" y=\"" << Num(c.y() + 5.0)
        << "\">" << Escape(Label(o.name)) << "</text>\n";
  }
  svg << "</g>\n";

  svg << "<g id=\"start\">";
  for (const Eigen::Vector2d& p : DistinctEnds(d, true)) {
    const Eigen::Vector2d s = frame(p);
    svg << "<circle cx=\"" << Num(s.x()) << "\" cy=\"" << Num(s.y())
        << "\" r=\"8\" fill=\"#2e7d32\" stroke=\"#ffffff\" stroke-width=\"2\"/>";
  }
  svg << "</g>\n<g id=\"goal\">";
  for (const Eigen::Vector2d& p : DistinctEnds(d, false)) {
    const Eigen::Vector2d g = frame(p);
    svg << "<path d=\"M " << Num(g.x()) << " " << Num(g.y()) << " l -9 -18 a 9 9 0 1 1 18 0 z\" "
        << "fill=\"#fbc02d\" stroke=\"#5d4037\" stroke-width=\"2\"/>";
  }
  svg << "</g>\n";

  svg << "<g id=\"legend\">\n";
  double y = legend_top;
  for (const auto& g : groups) {
    svg << "<rect x=\"24\" y=\"" << Num(y - 7) << "\" width=\"22\" height=\"14\" rx=\"3\" fill=\"" << g.second
        << "\" stroke=\"#3e2723\"/><text x=\"58\" y=\"" << Num(y + 5) << "\">" << Escape(Label(g.first))
        << "</text>\n";
    y += 20.0;
  }
  for (size_t i = 0; i < d.paths.size(); ++i) {
    const svg::TrajectoryStyle& style = svg::kTrajectoryStyles[i];
    if (d.paths[i].empty()) continue;
    svg << "<line x1=\"20\" y1=\"" << Num(y) << "\" x2=\"50\" y2=\"" << Num(y) << "\" stroke=\"" << style.colour
        << "\" stroke-width=\"" << style.width << "\"";
    if (*style.dash) svg << " stroke-dasharray=\"" << style.dash << "\"";
    svg << "/><text x=\"58\" y=\"" << Num(y + 5) << "\">trajectory " << style.label << "</text>\n";
    y += 20.0;
  }
  svg << "<circle cx=\"35\" cy=\"" << Num(y) << "\" r=\"6\" fill=\"#2e7d32\"/><text x=\"58\" y=\"" << Num(y + 5)
      << "\">start</text>\n";
  y += 20.0;
  svg << "<circle cx=\"35\" cy=\"" << Num(y) << "\" r=\"6\" fill=\"#fbc02d\" stroke=\"#5d4037\"/><text x=\"58\" y=\""
      << Num(y + 5) << "\">goal</text>\n";
  y += 20.0;
  svg << "<rect x=\"28\" y=\"" << Num(y - 7) << "\" width=\"14\" height=\"14\" rx=\"3\" fill=\"#455a64\"/>"
      << "<text x=\"58\" y=\"" << Num(y + 5) << "\">robot base</text>\n</g>\n";
  if (!d.caption.empty())
    svg << "<text id=\"caption\" x=\"20\" y=\"" << Num(caption_y + 8) << "\" font-size=\"13\" fill=\"#333333\">"
        << Escape(d.caption) << "</text>\n";
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace cred
