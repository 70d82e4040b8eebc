#include "domains/navigation/map_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include "common/check.h"
#include "domains/svg_util.h"

namespace cred {

namespace {

using svg::Escape;
using svg::Num;

// Maps metres (y north) to pixels (y down).
class Frame {
 public:
  Frame(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double width_px, double margin)
      : lo_(lo), hi_(hi), margin_(margin) {
    const Eigen::Vector2d span = (hi - lo).cwiseMax(1e-9);
    scale_ = (width_px - 2 * margin) / std::max(span.x(), span.y());
    width_ = span.x() * scale_ + 2 * margin;
    height_ = span.y() * scale_ + 2 * margin;
  }
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const {
    return {margin_ + (p.x() - lo_.x()) * scale_, margin_ + (hi_.y() - p.y()) * scale_};
  }
  double width() const { return width_; }
  double height() const { return height_; }
  double pixels_per_metre() const { return scale_; }

 private:
  Eigen::Vector2d lo_, hi_;
  double margin_, scale_ = 1.0, width_ = 0.0, height_ = 0.0;
};

// How often a path drives each of its stretches (path[k]..path[k+1], either
// way): a route that repeats a street must look different from one that
// does not. Ends are compared rounded to 0.1 m.
std::vector<int> StretchCounts(const std::vector<Eigen::Vector2d>& path) {
  using End = std::pair<long, long>;
  const auto end = [](const Eigen::Vector2d& p) { return End(std::lround(p.x() * 10), std::lround(p.y() * 10)); };
  std::vector<std::pair<End, End>> stretches;
  std::map<std::pair<End, End>, int> count;
  for (size_t k = 0; k + 1 < path.size(); ++k) {
    auto a = end(path[k]), b = end(path[k + 1]);
    if (b < a) std::swap(a, b);
    stretches.emplace_back(a, b);
    if (a != b) ++count[{a, b}];
  }
  std::vector<int> times;
  for (const auto& s : stretches) times.push_back(s.first == s.second ? 1 : count[s]);
  return times;
}

// A scale bar of a round length, at most a quarter of the picture's width.
std::string ScaleBar(const Frame& frame, double x, double y) {
  double metres = 1;
  for (double m : {1., 2., 5., 10., 20., 50., 100., 200., 500., 1000., 2000., 5000., 10000., 20000., 50000.}) {
    if (m * frame.pixels_per_metre() <= frame.width() / 4) metres = m;
  }
  const double px = metres * frame.pixels_per_metre();
  std::ostringstream svg;
  svg << "<g id=\"scale-bar\" stroke=\"#222222\" stroke-width=\"2\">"
      << "<line x1=\"" << Num(x - px) << "\" y1=\"" << Num(y) << "\" x2=\"" << Num(x) << "\" y2=\"" << Num(y)
      << "\"/><line x1=\"" << Num(x - px) << "\" y1=\"" << Num(y - 5) << "\" x2=\"" << Num(x - px) << "\" y2=\""
      << Num(y + 5) << "\"/><line x1=\"" << Num(x) << "\" y1=\"" << Num(y - 5) << "\" x2=\"" << Num(x) << "\" y2=\""
      << Num(y + 5) << "\"/><text x=\"" << Num(x - px / 2) << "\" y=\"" << Num(y - 8)
      << "\" text-anchor=\"middle\" stroke=\"none\" fill=\"#222222\">"
      << (metres >= 1000 ? std::to_string(static_cast<int>(metres / 1000)) + " km"
                         : std::to_string(static_cast<int>(metres)) + " m")
      << "</text></g>\n";
  return svg.str();
}

std::string Points(const Frame& frame, const std::vector<Eigen::Vector2d>& points) {
  std::string out;
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d q = frame(p);
    if (!out.empty()) out += ' ';
    out += Num(q.x()) + "," + Num(q.y());
  }
  return out;
}

using svg::Arrowheads;

bool Finite(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

}  // namespace

std::string RenderMapSvg(const MapPicture& picture) {
  CRED_CHECK_ARG(picture.trajectories.size() <= 2,
                 "at most two trajectories (A and B) can be drawn, got " << picture.trajectories.size());
  CRED_CHECK_ARG(!picture.streets.empty(), "the picture has no streets");
  CRED_CHECK_ARG(std::isfinite(picture.width_px) && picture.width_px >= 200.0,
                 "width_px = " << picture.width_px << " must be at least 200");
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  auto extend = [&](const Eigen::Vector2d& p) {
    CRED_CHECK_ARG(Finite(p), "a drawing coordinate is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const MapPicture::Street& s : picture.streets)
    for (const Eigen::Vector2d& p : s.points) extend(p);
  extend(picture.start);
  extend(picture.goal);
  int drawn = 0;  // null entries are slots left out
  for (const Trajectory* t : picture.trajectories) {
    if (t == nullptr) continue;
    ++drawn;
    for (const Eigen::Vector2d& p : t->path) extend(p);
  }
  const Frame frame(lo, hi, picture.width_px, 40.0);
  const int legend_rows = static_cast<int>(picture.legend.size()) + drawn + 2;
  const double legend_top = frame.height() + 10.0;
  const double height = legend_top + 20.0 * legend_rows + 30.0;

  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Num(frame.width()) << "\" height=\""
      << Num(height) << "\" viewBox=\"0 0 " << Num(frame.width()) << " " << Num(height)
      << "\" font-family=\"sans-serif\" font-size=\"14\">\n"
      << "<title>" << Escape(picture.title) << "</title>\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n"
      << "<g id=\"streets\" fill=\"none\" stroke-width=\"4\" stroke-linecap=\"round\" "
         "stroke-linejoin=\"round\">\n";
  for (const MapPicture::Street& s : picture.streets)
    svg << "<polyline stroke=\"" << Escape(s.colour) << "\" points=\"" << Points(frame, s.points)
        << "\"/>\n";
  svg << "</g>\n";

  for (size_t i = 0; i < picture.trajectories.size(); ++i) {
    const svg::TrajectoryStyle& style = svg::kTrajectoryStyles[i];
    if (picture.trajectories[i] == nullptr) continue;
    const Trajectory& t = *picture.trajectories[i];
    svg << "<g id=\"" << style.id << "\">\n";
    if (!t.path.empty()) {
      std::vector<Eigen::Vector2d> px;
      for (const Eigen::Vector2d& p : t.path) px.push_back(frame(p));
      svg << "<polyline fill=\"none\" stroke=\"" << style.colour << "\" stroke-width=\"" << style.width
          << "\" stroke-opacity=\"0.85\" stroke-linecap=\"round\" stroke-linejoin=\"round\"";
      if (*style.dash) svg << " stroke-dasharray=\"" << style.dash << "\"";
      svg << " points=\"" << Points(frame, t.path) << "\"/>\n"
          << Arrowheads(px, style.colour, style.width + 2.0);
      // Labels sit off the start, A above and B below, so both stay legible.
      const double dy = i == 0 ? -14.0 : 24.0;
      svg << "<text x=\"" << Num(px.front().x() + 10.0) << "\" y=\"" << Num(px.front().y() + dy)
          << "\" fill=\"" << style.colour << "\" font-weight=\"bold\" font-size=\"18\">" << style.label
          << "</text>\n";
      // Streets driven more than once: "×n" once in the middle of each run
      // of stretches driven n times (a run driven back and forth is labelled once).
      const std::vector<int> times = StretchCounts(t.path);
      std::set<std::pair<long, long>> labelled;
      for (size_t k = 0; k < times.size();) {
        const int n = times[k];
        size_t end = k + 1;
        while (end < times.size() && times[end] == n) ++end;
        if (n > 1) {
          const Eigen::Vector2d m = px[(k + end) / 2];
          if (labelled.insert({std::lround(m.x() / 8), std::lround(m.y() / 8)}).second) {
            svg << "<text class=\"repeat\" x=\"" << Num(m.x() + 6.0) << "\" y=\""
                << Num(m.y() + (i == 0 ? -6.0 : 14.0)) << "\" fill=\"" << style.colour
                << "\" font-weight=\"bold\" font-size=\"14\" stroke=\"#ffffff\" stroke-width=\"3\" "
                << "paint-order=\"stroke\">\u00d7" << n << "</text>\n";
          }
        }
        k = end;
      }
    }
    svg << "</g>\n";
  }

  const Eigen::Vector2d s = frame(picture.start), g = frame(picture.goal);
  svg << "<g id=\"start\"><circle cx=\"" << Num(s.x()) << "\" cy=\"" << Num(s.y())
      << "\" r=\"8\" fill=\"#2e7d32\" stroke=\"#ffffff\" stroke-width=\"2\"/><text x=\"" << Num(s.x() - 14)
      << "\" y=\"" << Num(s.y() + 5)
      << "\" text-anchor=\"end\" fill=\"#2e7d32\" font-weight=\"bold\">start</text></g>\n"
      << "<g id=\"goal\"><path d=\"M " << Num(g.x()) << " " << Num(g.y()) << " l -9 -18 a 9 9 0 1 1 18 0 z\" "
      << "fill=\"#fbc02d\" stroke=\"#5d4037\" stroke-width=\"2\"/><text x=\"" << Num(g.x() - 16) << "\" y=\""
      << Num(g.y() + 20) << "\" fill=\"#5d4037\" font-weight=\"bold\">goal</text></g>\n";

  svg << "<g id=\"legend\">\n";
  double y = legend_top;
  for (const MapPicture::LegendEntry& e : picture.legend) {
    svg << "<line x1=\"20\" y1=\"" << Num(y) << "\" x2=\"50\" y2=\"" << Num(y) << "\" stroke=\""
        << Escape(e.colour) << "\" stroke-width=\"5\"/><text x=\"58\" y=\"" << Num(y + 5) << "\">"
        << Escape(e.label) << "</text>\n";
    y += 20.0;
  }
  for (size_t i = 0; i < picture.trajectories.size(); ++i) {
    const svg::TrajectoryStyle& style = svg::kTrajectoryStyles[i];
    if (picture.trajectories[i] == nullptr) continue;
    svg << "<line x1=\"20\" y1=\"" << Num(y) << "\" x2=\"50\" y2=\"" << Num(y) << "\" stroke=\""
        << style.colour << "\" stroke-width=\"" << style.width << "\"";
    if (*style.dash) svg << " stroke-dasharray=\"" << style.dash << "\"";
    svg << "/><text x=\"58\" y=\"" << Num(y + 5) << "\">trajectory " << style.label << "</text>\n";
    y += 20.0;
  }
  svg << "<circle cx=\"35\" cy=\"" << Num(y) << "\" r=\"6\" fill=\"#2e7d32\"/><text x=\"58\" y=\""
      << Num(y + 5) << "\">start</text>\n";
  y += 20.0;
  svg << "<circle cx=\"35\" cy=\"" << Num(y) << "\" r=\"6\" fill=\"#fbc02d\" stroke=\"#5d4037\"/><text x=\"58\" y=\""
      << Num(y + 5) << "\">goal</text>\n</g>\n";
  svg << ScaleBar(frame, frame.width() - 20.0, legend_top + 10.0);
  if (!picture.credit.empty())
    svg << "<text id=\"credit\" x=\"" << Num(frame.width() - 10.0) << "\" y=\"" << Num(height - 10.0)
        << "\" text-anchor=\"end\" font-size=\"12\" fill=\"#444444\">" << Escape(picture.credit)
        << "</text>\n";
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace cred
