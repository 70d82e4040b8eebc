#include "domains/tabletop/tabletop_svg.h"

#include <expat.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "domains/tabletop/layout.h"

namespace cred {
namespace {

using ::testing::HasSubstr;

// A small DOM from a real XML parse.
struct Element {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<std::unique_ptr<Element>> children;
  std::string text;  // character data directly inside

  std::string Attribute(const std::string& key) const {
    const auto it = attributes.find(key);
    return it == attributes.end() ? std::string() : it->second;
  }
  // Every element below (not this one) with the given name, in document order.
  void FindAll(const std::string& element, std::vector<const Element*>* out) const {
    for (const auto& child : children) {
      if (child->name == element) out->push_back(child.get());
      child->FindAll(element, out);
    }
  }
  std::vector<const Element*> All(const std::string& element) const {
    std::vector<const Element*> out;
    FindAll(element, &out);
    return out;
  }
  const Element* ById(const std::string& id) const {
    for (const auto& child : children) {
      if (child->Attribute("id") == id) return child.get();
      if (const Element* found = child->ById(id)) return found;
    }
    return nullptr;
  }
  std::string AllText() const {
    std::string out = text;
    for (const auto& child : children) out += " " + child->AllText();
    return out;
  }
};

struct Document {
  bool well_formed = false;
  Element root;  // a holder: the document element is its only child
};

Document Parse(const std::string& svg) {
  struct State {
    Document document;
    std::vector<Element*> open;
  } state;
  state.open.push_back(&state.document.root);
  XML_Parser parser = XML_ParserCreate("UTF-8");
  XML_SetUserData(parser, &state);
  XML_SetElementHandler(
      parser,
      [](void* data, const XML_Char* name, const XML_Char** attributes) {
        State& s = *static_cast<State*>(data);
        auto element = std::make_unique<Element>();
        element->name = name;
        for (int i = 0; attributes[i]; i += 2) element->attributes[attributes[i]] = attributes[i + 1];
        Element* raw = element.get();
        s.open.back()->children.push_back(std::move(element));
        s.open.push_back(raw);
      },
      [](void* data, const XML_Char*) { static_cast<State*>(data)->open.pop_back(); });
  XML_SetCharacterDataHandler(parser, [](void* data, const XML_Char* text, int length) {
    static_cast<State*>(data)->open.back()->text.append(text, length);
  });
  state.document.well_formed = XML_Parse(parser, svg.data(), static_cast<int>(svg.size()), 1) == XML_STATUS_OK;
  XML_ParserFree(parser);
  return std::move(state.document);
}

std::vector<Eigen::Vector2d> PolylinePoints(const Element& polyline) {
  std::vector<Eigen::Vector2d> points;
  std::istringstream in(polyline.Attribute("points"));
  double x = 0.0, y = 0.0;
  char comma = 0;
  while (in >> x >> comma >> y) points.emplace_back(x, y);
  return points;
}

// The centre of an object's shape (rect or ellipse), in pixels.
Eigen::Vector2d ShapeCentre(const Element& object) {
  for (const auto& child : object.children) {
    if (child->name == "rect")
      return {std::stod(child->Attribute("x")) + std::stod(child->Attribute("width")) / 2,
              std::stod(child->Attribute("y")) + std::stod(child->Attribute("height")) / 2};
    if (child->name == "ellipse") return {std::stod(child->Attribute("cx")), std::stod(child->Attribute("cy"))};
  }
  ADD_FAILURE() << "object without a shape";
  return Eigen::Vector2d::Zero();
}

// A table in front of a robot at the origin facing +y: its left is −x. Row 0
// of the grid is nearest the robot, column 0 on its left.
TabletopDrawing Table() {
  TabletopDrawing d;
  d.table_min = Eigen::Vector2d(-0.5, 0.2);
  d.table_max = Eigen::Vector2d(0.5, 1.0);
  d.grid_min = Eigen::Vector2d(-0.4, 0.3);
  d.grid_max = Eigen::Vector2d(0.4, 0.9);
  d.robot_base = Eigen::Vector2d(0.0, 0.0);
  const char* groups[kTabletopObjects] = {"fruit",       "electronics", "electronics", "accessories",
                                          "electronics", "electronics", "accessories"};
  const char* shapes[kTabletopObjects] = {"sphere", "box", "box", "ellipsoid", "cylinder", "box", "ellipsoid"};
  const int cells[kTabletopObjects] = {0, 3, 5, 6, 9, 12, 15};
  for (int o = 0; o < kTabletopObjects; ++o) {
    TabletopDrawing::Object object;
    object.name = TabletopObjectNames()[o];
    object.group = groups[o];
    object.shape = shapes[o];
    const int row = cells[o] / 4, col = cells[o] % 4;
    object.centre = Eigen::Vector2d(-0.3 + 0.2 * col, 0.375 + 0.15 * row);
    object.half_size = Eigen::Vector2d(0.06, 0.04);
    d.objects.push_back(object);
  }
  d.paths.push_back({{-0.45, 0.3}, {-0.1, 0.6}, {0.2, 0.65}, {0.45, 0.85}});
  d.paths.push_back({{-0.45, 0.3}, {-0.45, 0.95}, {0.45, 0.85}});
  d.caption = "features: fruit 1, accessories 0, electronics 2, length 1.3 m";
  return d;
}

// The whole drawing turned by quarter_turns · 90° about the origin.
TabletopDrawing Turned(TabletopDrawing d, int quarter_turns) {
  auto turn = [&](Eigen::Vector2d p) {
    for (int k = 0; k < quarter_turns; ++k) p = Eigen::Vector2d(-p.y(), p.x());
    return p;
  };
  auto turn_box = [&](Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
    const Eigen::Vector2d a = turn(*lo), b = turn(*hi);
    *lo = a.cwiseMin(b);
    *hi = a.cwiseMax(b);
  };
  turn_box(&d.table_min, &d.table_max);
  turn_box(&d.grid_min, &d.grid_max);
  d.robot_base = turn(d.robot_base);
  for (auto& o : d.objects) {
    o.centre = turn(o.centre);
    if (quarter_turns % 2) std::swap(o.half_size.x(), o.half_size.y());
  }
  for (auto& path : d.paths)
    for (auto& p : path) p = turn(p);
  return d;
}

const Element* Object(const Element& root, const std::string& name) {
  for (const Element* g : root.All("g"))
    if (g->Attribute("class") == "object" && g->Attribute("data-name") == name) return g;
  return nullptr;
}

// The text of an object's label (drawn in the "labels" group, over the paths).
std::string Label(const Element& root, const std::string& name) {
  const Element* labels = root.ById("labels");
  if (labels == nullptr) return "<no labels group>";
  for (const Element* text : labels->All("text"))
    if (text->Attribute("data-name") == name) return text->text;
  return "<no label for " + name + ">";
}

TEST(TabletopSvg, DrawsLabelledObjectsBothPathsAndTheLegend) {
  const TabletopDrawing drawing = Table();
  const Document doc = Parse(DrawTabletopSvg(drawing));
  ASSERT_TRUE(doc.well_formed);
  ASSERT_EQ(doc.root.children.size(), 1u);
  const Element& svg = *doc.root.children[0];
  EXPECT_EQ(svg.name, "svg");
  for (const char* id : {"table", "grid", "objects", "labels", "robot", "start", "goal", "legend", "caption"})
    EXPECT_NE(svg.ById(id), nullptr) << id;
  EXPECT_EQ(svg.ById("grid")->All("line").size(), 10u);  // 5 + 5 lines bound 4 × 4 cells
  // Drawn in this order: objects, then the paths over them, then the labels.
  std::vector<std::string> order;
  for (const auto& child : svg.children) order.push_back(child->Attribute("id"));
  const auto position = [&](const std::string& id) { return std::find(order.begin(), order.end(), id) - order.begin(); };
  EXPECT_LT(position("objects"), position("trajectory-A"));
  EXPECT_LT(position("trajectory-A"), position("trajectory-B"));
  EXPECT_LT(position("trajectory-B"), position("labels"));

  // Every object is there, labelled (underscores as spaces), coloured by group.
  std::map<std::string, std::string> group_fill;
  for (const TabletopDrawing::Object& o : drawing.objects) {
    const Element* g = Object(svg, o.name);
    ASSERT_NE(g, nullptr) << o.name;
    EXPECT_EQ(g->Attribute("data-group"), o.group);
    std::string label = o.name;
    std::replace(label.begin(), label.end(), '_', ' ');
    EXPECT_EQ(Label(svg, o.name), label);
    EXPECT_EQ(g->All(o.shape == "box" ? "rect" : "ellipse").size(), 1u) << o.name;
    const auto [it, inserted] = group_fill.emplace(o.group, g->Attribute("fill"));
    EXPECT_EQ(it->second, g->Attribute("fill")) << "one colour per group: " << o.name;
  }
  ASSERT_EQ(group_fill.size(), 3u);
  EXPECT_NE(group_fill["fruit"], group_fill["electronics"]);
  EXPECT_NE(group_fill["fruit"], group_fill["accessories"]);
  EXPECT_NE(group_fill["accessories"], group_fill["electronics"]);

  // Each path is one polyline through all its points, A solid and B dashed
  // in different colours, with arrowheads.
  const Element* a = svg.ById("trajectory-A");
  const Element* b = svg.ById("trajectory-B");
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_EQ(a->All("polyline").size(), 1u);
  ASSERT_EQ(b->All("polyline").size(), 1u);
  const Element& line_a = *a->All("polyline")[0];
  const Element& line_b = *b->All("polyline")[0];
  EXPECT_EQ(PolylinePoints(line_a).size(), drawing.paths[0].size());
  EXPECT_EQ(PolylinePoints(line_b).size(), drawing.paths[1].size());
  EXPECT_NE(line_a.Attribute("stroke"), line_b.Attribute("stroke"));
  EXPECT_EQ(line_a.Attribute("stroke-dasharray"), "");
  EXPECT_NE(line_b.Attribute("stroke-dasharray"), "");
  EXPECT_GE(a->All("polygon").size(), 1u);
  EXPECT_GE(b->All("polygon").size(), 1u);
  for (const auto& colour : group_fill) {
    EXPECT_NE(colour.second, line_a.Attribute("stroke"));
    EXPECT_NE(colour.second, line_b.Attribute("stroke"));
  }

  // Both paths share start and goal: one marker each, at the path's ends.
  ASSERT_EQ(svg.ById("start")->All("circle").size(), 1u);
  const Element& start = *svg.ById("start")->All("circle")[0];
  const Eigen::Vector2d first = PolylinePoints(line_a).front();
  EXPECT_NEAR(std::stod(start.Attribute("cx")), first.x(), 0.11);
  EXPECT_NEAR(std::stod(start.Attribute("cy")), first.y(), 0.11);
  EXPECT_EQ(svg.ById("goal")->All("path").size(), 1u);

  // The legend names the groups (in their colours), both paths, the markers.
  const Element& legend = *svg.ById("legend");
  const std::string legend_text = legend.AllText();
  for (const char* entry : {"fruit", "accessories", "electronics", "trajectory A", "trajectory B", "start", "goal",
                            "robot base"})
    EXPECT_THAT(legend_text, HasSubstr(entry));
  std::vector<std::string> swatches;
  for (const Element* r : legend.All("rect")) swatches.push_back(r->Attribute("fill"));
  for (const auto& colour : group_fill) EXPECT_THAT(swatches, ::testing::Contains(colour.second));
  EXPECT_EQ(svg.ById("caption")->text, drawing.caption);
}

TEST(TabletopSvg, TheRobotIsAtTheBottomAndItsLeftOnTheLeft) {
  for (int turns = 0; turns < 4; ++turns) {
    SCOPED_TRACE("quarter turns " + std::to_string(turns));
    const Document doc = Parse(DrawTabletopSvg(Turned(Table(), turns)));
    ASSERT_TRUE(doc.well_formed);
    const Element& svg = *doc.root.children[0];
    const Element& robot = *svg.ById("robot")->All("rect")[0];
    const double robot_y = std::stod(robot.Attribute("y"));
    for (const std::string& name : TabletopObjectNames())
      EXPECT_GT(robot_y, ShapeCentre(*Object(svg, name)).y()) << name;
    // fruit: cell 0 (row 0, col 0), the robot's near left; piggy bank: cell 15
    // (row 3, col 3), its far right.
    const Eigen::Vector2d fruit = ShapeCentre(*Object(svg, "fruit"));
    const Eigen::Vector2d piggy = ShapeCentre(*Object(svg, "piggy_bank"));
    EXPECT_LT(fruit.x(), piggy.x());
    EXPECT_GT(fruit.y(), piggy.y());
    // Half sizes turn with the picture: the laptop (a box, 0.12 m wide along
    // the robot's left-right) is drawn wider than tall every time.
    const Element& laptop = *Object(svg, "laptop")->All("rect")[0];
    EXPECT_GT(std::stod(laptop.Attribute("width")), std::stod(laptop.Attribute("height")));
  }
}

TEST(TabletopSvg, OnePathOrNoneAndDistinctEnds) {
  TabletopDrawing d = Table();
  d.paths.resize(1);
  d.caption.clear();
  Document doc = Parse(DrawTabletopSvg(d));
  ASSERT_TRUE(doc.well_formed);
  EXPECT_NE(doc.root.children[0]->ById("trajectory-A"), nullptr);
  EXPECT_EQ(doc.root.children[0]->ById("trajectory-B"), nullptr);
  EXPECT_EQ(doc.root.children[0]->ById("caption"), nullptr);
  EXPECT_THAT(doc.root.children[0]->ById("legend")->AllText(), ::testing::Not(HasSubstr("trajectory B")));

  d.paths.clear();
  doc = Parse(DrawTabletopSvg(d));
  ASSERT_TRUE(doc.well_formed);
  EXPECT_EQ(doc.root.children[0]->ById("trajectory-A"), nullptr);
  EXPECT_TRUE(doc.root.children[0]->ById("start")->All("circle").empty());

  // Paths from different starts get a marker each.
  d = Table();
  d.paths[1].front() = Eigen::Vector2d(0.45, 0.3);
  doc = Parse(DrawTabletopSvg(d));
  EXPECT_EQ(doc.root.children[0]->ById("start")->All("circle").size(), 2u);
  EXPECT_EQ(doc.root.children[0]->ById("goal")->All("path").size(), 1u);
}

TEST(TabletopSvg, EscapesText) {
  TabletopDrawing d = Table();
  d.caption = "θ = <0.1 & \"z\">";
  d.objects[0].name = "a<b>&c";
  const Document doc = Parse(DrawTabletopSvg(d));
  ASSERT_TRUE(doc.well_formed);
  EXPECT_EQ(doc.root.children[0]->ById("caption")->text, d.caption);
  EXPECT_NE(Object(*doc.root.children[0], "a<b>&c"), nullptr);
  EXPECT_EQ(Label(*doc.root.children[0], "a<b>&c"), "a<b>&c");
}

TEST(TabletopSvg, RejectsBadDrawings) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  TabletopDrawing d = Table();
  d.paths.push_back(d.paths[0]);
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);  // three paths
  d = Table();
  d.paths[1].resize(1);
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.paths[0][2].x() = nan;
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.objects[3].centre.y() = nan;
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.objects[3].half_size.x() = -0.01;
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.objects[3].shape = "torus";
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.objects[3].group.clear();
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.table_max.x() = d.table_min.x();
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.grid_min = d.grid_max;
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.robot_base.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
  d = Table();
  d.width_px = 10.0;
  EXPECT_THROW(DrawTabletopSvg(d), InvalidArgument);
}

}  // namespace
}  // namespace cred
