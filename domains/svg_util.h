#pragma once
// Helpers shared by the domains' SVG drawings (navigation map, tabletop):
// escaping, coordinates, the look of trajectories A and B, and the arrowheads
// that show a trajectory's direction.

#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace cred::svg {

// How trajectory A (index 0) and B (index 1) are drawn, the same in every
// domain so a person sees one convention: A blue and solid, B magenta,
// dashed and narrower, so both show where they overlap.
struct TrajectoryStyle {
  const char* id;
  const char* label;
  const char* colour;
  double width;
  const char* dash;  // "" for solid
};
inline constexpr TrajectoryStyle kTrajectoryStyles[2] = {{"trajectory-A", "A", "#1f5fd6", 7.0, ""},
                                                         {"trajectory-B", "B", "#d61f9b", 3.5, "10 6"}};

// Escapes XML's special characters for text and attribute values.
inline std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A coordinate in pixels with one decimal: enough for a drawing, short files.
inline std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", v);
  return buffer;
}

// "x,y x,y …" of points already in pixels.
inline std::string Points(const std::vector<Eigen::Vector2d>& px) {
  std::string out;
  for (const Eigen::Vector2d& q : px) {
    if (!out.empty()) out += ' ';
    out += Num(q.x()) + "," + Num(q.y());
  }
  return out;
}

// Filled arrowheads (polygons of `size` pixels) every fifth of a polyline in
// pixels, at least 8 sizes apart, and one at its end.
inline std::string Arrowheads(const std::vector<Eigen::Vector2d>& px, const char* colour, double size) {
  double total = 0.0;
  for (size_t i = 1; i < px.size(); ++i) total += (px[i] - px[i - 1]).norm();
  if (total <= 0.0) return "";
  const double spacing = std::max(total / 5.0, 8.0 * size);
  std::ostringstream out;
  auto head = [&](const Eigen::Vector2d& tip, const Eigen::Vector2d& dir) {
    const Eigen::Vector2d normal(-dir.y(), dir.x());
    const Eigen::Vector2d back = tip - dir * (1.6 * size);
    const Eigen::Vector2d a = back + normal * size, b = back - normal * size;
    out << "<polygon fill=\"" << colour << "\" points=\"" << Points({tip, a, b}) << "\"/>\n";
  };
  double next = spacing / 2.0, walked = 0.0;
  Eigen::Vector2d dir(1.0, 0.0);
  for (size_t i = 1; i < px.size(); ++i) {
    const Eigen::Vector2d d = px[i] - px[i - 1];
    const double len = d.norm();
    if (len <= 0.0) continue;
    dir = d / len;
    for (; next <= walked + len && next < total - spacing / 3.0; next += spacing)
      head(px[i - 1] + dir * (next - walked), dir);
    walked += len;
  }
  head(px.back(), dir);
  return out.str();
}

}  // namespace cred::svg
