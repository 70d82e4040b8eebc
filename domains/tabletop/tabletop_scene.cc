#include "domains/tabletop/tabletop_scene.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <mutex>
#include <sstream>

#include "common/check.h"

namespace cred {
namespace {

using D = TabletopDimensions;
using Shape = TabletopPrimitive::Shape;
constexpr double kPi = 3.14159265358979323846;

// Offsets of the cup's centre along the quill from the forearm (metres).
constexpr double kForearmRise = 0.06;  // forearm above the upper arm
constexpr double kCupBelowQuill = D::kLinkHeight + kForearmRise - D::kCupTopHeight;

// MuJoCo calls mju_user_error for unrecoverable engine errors and would exit
// the process without a handler. Its own model compiler throws C++ exceptions
// through the engine the same way, so throwing here is what the library
// supports; warnings go to stderr instead of MUJOCO_LOG.TXT in the working
// directory.
void ThrowMujocoError(const char* message) {
  throw InvalidArgument(std::string("MuJoCo error: ") + message);
}
void PrintMujocoWarning(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }
void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowMujocoError;
    mju_user_warning = PrintMujocoWarning;
  });
}
// The XML compiler swaps the global handlers while it runs: one load at a time.
std::mutex& LoadMutex() {
  static std::mutex mutex;
  return mutex;
}

Eigen::Matrix3d RotX(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d RotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

TabletopPrimitive Part(Shape shape, Eigen::Vector3d pos, Eigen::Vector3d size,
                       Eigen::Matrix3d rot = Eigen::Matrix3d::Identity()) {
  TabletopPrimitive p;
  p.shape = shape;
  p.pos = pos;
  p.size = size;
  p.rot = rot;
  return p;
}

const char* MjcfType(Shape shape) {
  switch (shape) {
    case Shape::kBox: return "box";
    case Shape::kCylinder: return "cylinder";
    case Shape::kSphere: return "sphere";
    case Shape::kCapsule: return "capsule";
  }
  return "box";
}

// Distance of a 2-D or 3-D "box-like" excess vector q (SDF composition).
template <int N>
double ExcessToSdf(const Eigen::Matrix<double, N, 1>& q) {
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

const char* GroupColour(int object) {
  switch (static_cast<TabletopObject>(object)) {
    case TabletopObject::kFruit: return "0.85 0.25 0.15 1";
    case TabletopObject::kLaptop:
    case TabletopObject::kPhone:
    case TabletopObject::kCamera: return "0.25 0.3 0.4 1";
    default: return "0.75 0.55 0.7 1";
  }
}

}  // namespace

double TabletopPrimitive::SignedDistance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d l = rot.transpose() * (p - pos);
  switch (shape) {
    case Shape::kBox: return ExcessToSdf<3>(l.cwiseAbs() - size);
    case Shape::kCylinder:
      return ExcessToSdf<2>(Eigen::Vector2d(l.head<2>().norm() - size[0], std::abs(l.z()) - size[1]));
    case Shape::kSphere: return l.norm() - size[0];
    case Shape::kCapsule: {
      const double z = std::clamp(l.z(), -size[1], size[1]);
      return (l - Eigen::Vector3d(0, 0, z)).norm() - size[0];
    }
  }
  return 0.0;
}

double TabletopPrimitive::BoundingRadius() const {
  switch (shape) {
    case Shape::kBox: return size.norm();
    case Shape::kCylinder: return std::hypot(size[0], size[1]);
    case Shape::kSphere: return size[0];
    case Shape::kCapsule: return size[0] + size[1];
  }
  return 0.0;
}

bool TabletopPrimitive::FootprintContains(const Eigen::Vector2d& xy) const {
  // The signed distance of a convex shape is convex along the vertical line
  // through xy: ternary search for its minimum over the shape's height.
  const double r = BoundingRadius();
  if ((xy - pos.head<2>()).squaredNorm() > r * r) return false;
  double lo = pos.z() - r, hi = pos.z() + r;
  auto f = [&](double z) { return SignedDistance(Eigen::Vector3d(xy.x(), xy.y(), z)); };
  for (int i = 0; i < 60; ++i) {
    const double a = lo + (hi - lo) / 3.0, b = hi - (hi - lo) / 3.0;
    if (f(a) < f(b)) hi = b;
    else lo = a;
  }
  return f(0.5 * (lo + hi)) <= 0.0;
}

bool TabletopPlacedObject::FootprintContains(const Eigen::Vector2d& xy) const {
  for (const TabletopPrimitive& p : parts)
    if (p.FootprintContains(xy)) return true;
  return false;
}

std::vector<TabletopPrimitive> TabletopObjectParts(TabletopObject object) {
  using V = Eigen::Vector3d;
  switch (object) {
    case TabletopObject::kFruit:  // an apple and an orange
      return {Part(Shape::kSphere, V(-0.035, -0.01, 0.04), V(0.04, 0, 0)),
              Part(Shape::kSphere, V(0.04, 0.02, 0.045), V(0.045, 0, 0))};
    case TabletopObject::kLaptop: {
      // Base; the screen hinged at the base's rear edge, tilted back 15°.
      const double tilt = 15.0 * kPi / 180.0;
      const V hinge(0, 0.06, 0.02);
      const Eigen::Matrix3d r = RotX(-tilt);
      return {Part(Shape::kBox, V(0, -0.02, 0.01), V(0.11, 0.08, 0.01)),
              Part(Shape::kBox, hinge + r * V(0, 0, 0.08), V(0.11, 0.005, 0.08), r)};
    }
    case TabletopObject::kPhone:
      return {Part(Shape::kBox, V(0, 0, 0.005), V(0.036, 0.075, 0.005))};
    case TabletopObject::kGlasses:  // folded: two lenses, the bridge, the temples on top
      return {Part(Shape::kCylinder, V(-0.032, 0, 0.006), V(0.026, 0.006, 0)),
              Part(Shape::kCylinder, V(0.032, 0, 0.006), V(0.026, 0.006, 0)),
              Part(Shape::kBox, V(0, 0.01, 0.008), V(0.012, 0.004, 0.004)),
              Part(Shape::kBox, V(0, 0.02, 0.017), V(0.065, 0.004, 0.005))};
    case TabletopObject::kHeadphones:  // lying flat: two ear cups and the band
      return {Part(Shape::kCylinder, V(-0.06, -0.01, 0.02), V(0.045, 0.02, 0)),
              Part(Shape::kCylinder, V(0.06, -0.01, 0.02), V(0.045, 0.02, 0)),
              Part(Shape::kBox, V(0, 0.045, 0.012), V(0.07, 0.012, 0.012))};
    case TabletopObject::kCamera:  // body, lens towards the robot
      return {Part(Shape::kBox, V(0, 0.02, 0.045), V(0.065, 0.035, 0.045)),
              Part(Shape::kCylinder, V(0, -0.04, 0.045), V(0.03, 0.025, 0), RotX(kPi / 2))};
    case TabletopObject::kPiggyBank: {  // body along x on four legs, snout at +x
      std::vector<TabletopPrimitive> parts = {
          Part(Shape::kCapsule, V(0, 0, 0.085), V(0.055, 0.035, 0), RotY(kPi / 2)),
          Part(Shape::kCylinder, V(0.1, 0, 0.09), V(0.022, 0.012, 0), RotY(kPi / 2))};
      for (double x : {-0.04, 0.04})
        for (double y : {-0.03, 0.03}) parts.push_back(Part(Shape::kCylinder, V(x, y, 0.015), V(0.012, 0.015, 0)));
      return parts;
    }
  }
  return {};
}

std::string TabletopObjectDrawShape(TabletopObject object) {
  switch (object) {
    case TabletopObject::kFruit:
    case TabletopObject::kPiggyBank:
    case TabletopObject::kHeadphones:
    case TabletopObject::kGlasses: return "ellipsoid";
    default: return "box";
  }
}

Eigen::Vector2d TabletopCellCentre(int cell) {
  CRED_CHECK_ARG(cell >= 0 && cell < kTabletopCells, "cell " << cell << " is outside [0, " << kTabletopCells << ")");
  const int row = cell / kTabletopGridSize, col = cell % kTabletopGridSize;
  return {D::kGridX0 + (col + 0.5) * D::kCell, D::kGridY0 + (row + 0.5) * D::kCell};
}

void TabletopScene::DataDeleter::operator()(mjData_* d) const { mj_deleteData(d); }

std::string TabletopScene::MakeMjcf(const TabletopLayout& layout) {
  CheckLayout(layout);
  return Mjcf(&layout);
}

std::string TabletopScene::Mjcf(const TabletopLayout* layout) {
  std::ostringstream x;
  x << std::setprecision(9);
  x << "<mujoco model=\"cred_tabletop\">\n"
    << "  <compiler angle=\"radian\"/>\n"
    << "  <option timestep=\"0.002\"/>\n"
    // A small arena: mjData is made per planning call.
    << "  <size nconmax=\"50\" njmax=\"150\" nstack=\"20000\"/>\n"
    // For the offscreen picture only: a sky and a brighter headlight (no
    // geoms, so ray casts and contacts are unchanged).
    << "  <visual><headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.6 0.6 0.6\"/></visual>\n"
    << "  <asset><texture type=\"skybox\" builtin=\"gradient\" rgb1=\"0.75 0.85 0.95\" "
       "rgb2=\"0.98 0.98 1\" width=\"32\" height=\"32\"/></asset>\n"
    // Arm geoms collide with everything else, nothing else collides.
    << "  <default>\n"
    << "    <geom contype=\"0\" conaffinity=\"1\" group=\"0\"/>\n"
    << "    <default class=\"arm\"><geom contype=\"1\" conaffinity=\"0\" group=\"1\" rgba=\"0.8 0.8 0.85 1\"/></default>\n"
    << "  </default>\n"
    << "  <worldbody>\n"
    << "    <light pos=\"0 0.8 2.5\" dir=\"0 0 -1\"/>\n";
  if (layout != nullptr) AppendTableAndObjects(*layout, &x);
  AppendArm(&x);
  return x.str();
}

void TabletopScene::AppendTableAndObjects(const TabletopLayout& layout, std::ostringstream* out) {
  std::ostringstream& x = *out;
  auto vec = [](const Eigen::Vector3d& v) {
    std::ostringstream s;
    s << std::setprecision(9) << v.x() << " " << v.y() << " " << v.z();
    return s.str();
  };
  x << "    <geom name=\"floor\" type=\"plane\" group=\"2\" pos=\"0 0 " << -D::kTableHeight
    << "\" size=\"3 3 0.1\" rgba=\"0.6 0.6 0.6 1\"/>\n";
  const double tx = 0.5 * (D::kTableXMax - D::kTableXMin), ty = 0.5 * (D::kTableYMax - D::kTableYMin);
  const Eigen::Vector3d table_centre(0.5 * (D::kTableXMax + D::kTableXMin), 0.5 * (D::kTableYMax + D::kTableYMin),
                                     -0.02);
  x << "    <geom name=\"table\" type=\"box\" group=\"2\" pos=\"" << vec(table_centre) << "\" size=\"" << tx << " "
    << ty << " 0.02\" rgba=\"0.55 0.4 0.25 1\"/>\n";
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d leg(table_centre.x() + sx * (tx - 0.05), table_centre.y() + sy * (ty - 0.05),
                                -0.5 * D::kTableHeight);
      x << "    <geom type=\"box\" group=\"2\" pos=\"" << vec(leg) << "\" size=\"0.03 0.03 "
        << 0.5 * D::kTableHeight - 0.04 << "\" rgba=\"0.45 0.32 0.2 1\"/>\n";
    }
  const auto& names = TabletopObjectNames();
  for (int o = 0; o < kTabletopObjects; ++o) {
    const Eigen::Vector2d c = TabletopCellCentre(layout.cell[o]);
    const std::vector<TabletopPrimitive> parts = TabletopObjectParts(static_cast<TabletopObject>(o));
    for (size_t k = 0; k < parts.size(); ++k) {
      const TabletopPrimitive& p = parts[k];
      const Eigen::Quaterniond q(p.rot);
      x << "    <geom name=\"" << names[o] << "_" << k << "\" type=\"" << MjcfType(p.shape) << "\" pos=\""
        << vec(p.pos + Eigen::Vector3d(c.x(), c.y(), 0)) << "\" quat=\"" << q.w() << " " << q.x() << " " << q.y()
        << " " << q.z() << "\" size=\"" << vec(p.size).c_str() << "\" rgba=\"" << GroupColour(o) << "\"/>\n";
    }
  }
}

void TabletopScene::AppendArm(std::ostringstream* out) {
  std::ostringstream& x = *out;
  // The SCARA: a column beside the table's near edge, two links, the quill, the cup.
  x << "    <geom name=\"column\" class=\"arm\" type=\"cylinder\" fromto=\"0 0 " << -D::kTableHeight << " 0 0 "
    << D::kLinkHeight - 0.04 << "\" size=\"0.07\"/>\n"
    << "    <body name=\"upper_arm\" pos=\"0 0 " << D::kLinkHeight << "\">\n"
    << "      <joint name=\"shoulder\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" range=\""
    << JointLower()[0] << " " << JointUpper()[0] << "\" damping=\"5\"/>\n"
    << "      <geom name=\"upper_arm\" class=\"arm\" type=\"capsule\" fromto=\"0 0 0 " << D::kLink
    << " 0 0\" size=\"0.04\"/>\n"
    << "      <body name=\"forearm\" pos=\"" << D::kLink << " 0 " << kForearmRise << "\">\n"
    << "        <joint name=\"elbow\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" range=\"" << JointLower()[1]
    << " " << JointUpper()[1] << "\" damping=\"3\"/>\n"
    << "        <geom name=\"forearm\" class=\"arm\" type=\"capsule\" fromto=\"0 0 0 " << D::kLink
    << " 0 0\" size=\"0.035\"/>\n"
    << "        <body name=\"quill\" pos=\"" << D::kLink << " 0 0\">\n"
    << "          <joint name=\"quill\" type=\"slide\" axis=\"0 0 1\" limited=\"true\" range=\"" << JointLower()[2]
    << " " << JointUpper()[2] << "\" damping=\"20\"/>\n"
    << "          <geom name=\"quill\" class=\"arm\" type=\"cylinder\" fromto=\"0 0 0.4 0 0 "
    << -kCupBelowQuill + D::kCupHalfHeight << "\" size=\"0.012\"/>\n"
    << "          <body name=\"cup\" pos=\"0 0 " << -kCupBelowQuill << "\">\n"
    << "            <geom name=\"cup\" class=\"arm\" type=\"cylinder\" size=\"" << D::kCupRadius << " "
    << D::kCupHalfHeight << "\" rgba=\"0.95 0.95 0.9 1\" mass=\"0.35\"/>\n"
    << "            <site name=\"cup\" pos=\"0 0 0\" size=\"0.01\"/>\n"
    << "          </body>\n        </body>\n      </body>\n    </body>\n"
    << "  </worldbody>\n"
    // Position servos hold the arm where it is told, so the model can be stepped.
    << "  <actuator>\n"
    << "    <position name=\"shoulder\" joint=\"shoulder\" kp=\"400\"/>\n"
    << "    <position name=\"elbow\" joint=\"elbow\" kp=\"200\"/>\n"
    << "    <position name=\"quill\" joint=\"quill\" kp=\"2000\"/>\n"
    << "  </actuator>\n"
    << "</mujoco>\n";
}

mjModel_* TabletopScene::LoadModelFromString(const std::string& mjcf) {
  InstallMujocoHandlers();
  // mjVFS holds 2000 file slots of 1000-byte names: far too big for the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kName = "cred_tabletop.xml";
  CRED_CHECK_ARG(mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(mjcf.size())) == 0,
                 "could not make the in-memory MJCF file");
  const int index = mj_findFileVFS(vfs.get(), kName);
  std::memcpy(vfs->filedata[index], mjcf.data(), mjcf.size());
  char error[1000] = "";
  mjModel* model = nullptr;
  {
    std::lock_guard<std::mutex> lock(LoadMutex());
    model = mj_loadXML(kName, vfs.get(), error, sizeof(error));
  }
  mj_deleteVFS(vfs.get());
  CRED_CHECK_ARG(model != nullptr, "MuJoCo could not load the MJCF: " << error);
  return model;
}

Eigen::Vector3d TabletopScene::JointLower() { return {-kPi, 0.15, D::kSlideMin}; }
Eigen::Vector3d TabletopScene::JointUpper() { return {kPi, 2.9, 0.0}; }
Eigen::Vector3d TabletopScene::StartCup() { return {D::kStartX, D::kEndpointY, D::kEndpointZ}; }
Eigen::Vector3d TabletopScene::GoalCup() { return {D::kGoalX, D::kEndpointY, D::kEndpointZ}; }

Eigen::Vector3d TabletopScene::InverseKinematics(const Eigen::Vector3d& cup) {
  CRED_CHECK_ARG(cup.allFinite(), "the cup position is not finite");
  const double l = D::kLink;
  const double r2 = cup.head<2>().squaredNorm();
  const double c = (r2 - 2.0 * l * l) / (2.0 * l * l);
  CRED_CHECK_ARG(c >= -1.0 && c <= 1.0, "cup (" << cup.transpose() << ") is out of the arm's reach");
  const double elbow = std::acos(c);
  const double shoulder = std::atan2(cup.y(), cup.x()) - std::atan2(l * std::sin(elbow), l + l * std::cos(elbow));
  const Eigen::Vector3d q(shoulder, elbow, cup.z() - D::kCupTopHeight);
  CRED_CHECK_ARG((q.array() >= JointLower().array()).all() && (q.array() <= JointUpper().array()).all(),
                 "cup (" << cup.transpose() << ") needs q = (" << q.transpose() << "), outside the joint limits");
  return q;
}

TabletopScene::TabletopScene(const TabletopLayout& layout)
    : layout_(layout), mjcf_(MakeMjcf(layout)), model_(LoadModelFromString(mjcf_)) {
  const auto& names = TabletopObjectNames();
  for (int o = 0; o < kTabletopObjects; ++o) {
    TabletopPlacedObject placed;
    placed.object = o;
    placed.centre = TabletopCellCentre(layout.cell[o]);
    const Eigen::Vector3d offset(placed.centre.x(), placed.centre.y(), 0.0);
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
    for (TabletopPrimitive p : TabletopObjectParts(static_cast<TabletopObject>(o))) {
      p.pos += offset;
      // Footprint bounds of a part: extreme points along x and y of the shape.
      Eigen::Vector3d ext;
      for (int a = 0; a < 3; ++a) {
        const Eigen::Vector3d axis = Eigen::Vector3d::Unit(a);
        const Eigen::Vector3d l = p.rot.transpose() * axis;  // world axis in local coordinates
        switch (p.shape) {
          case Shape::kBox: ext[a] = l.cwiseAbs().dot(p.size); break;
          case Shape::kCylinder: ext[a] = p.size[0] * l.head<2>().norm() + p.size[1] * std::abs(l.z()); break;
          case Shape::kSphere: ext[a] = p.size[0]; break;
          case Shape::kCapsule: ext[a] = p.size[0] + p.size[1] * std::abs(l.z()); break;
        }
      }
      lo = lo.cwiseMin(p.pos.head<2>() - ext.head<2>());
      hi = hi.cwiseMax(p.pos.head<2>() + ext.head<2>());
      placed.parts.push_back(p);
      obstacles_.push_back(p);
      obstacle_object_.push_back(o);
    }
    placed.footprint_centre = 0.5 * (lo + hi);
    placed.footprint_half = 0.5 * (hi - lo);
    objects_.push_back(std::move(placed));
  }
  TabletopPrimitive table;
  table.shape = Shape::kBox;
  table.pos = Eigen::Vector3d(0.5 * (D::kTableXMax + D::kTableXMin), 0.5 * (D::kTableYMax + D::kTableYMin), -0.02);
  table.size = Eigen::Vector3d(0.5 * (D::kTableXMax - D::kTableXMin), 0.5 * (D::kTableYMax - D::kTableYMin), 0.02);
  obstacles_.push_back(table);
  obstacle_object_.push_back(-1);

  for (const TabletopPrimitive& p : obstacles_) obstacle_radius_.push_back(p.BoundingRadius());
  geom_object_.assign(model_->ngeom, -1);
  for (int g = 0; g < model_->ngeom; ++g) {
    const char* name = mj_id2name(model_, mjOBJ_GEOM, g);
    if (name == nullptr || model_->geom_group[g] != 0) continue;
    const std::string n(name);
    for (int o = 0; o < kTabletopObjects; ++o)
      if (n.rfind(names[o] + "_", 0) == 0 && n.find_first_not_of("0123456789", names[o].size() + 1) == std::string::npos)
        geom_object_[g] = o;
  }
  cup_site_ = mj_name2id(model_, mjOBJ_SITE, "cup");
  cup_body_ = mj_name2id(model_, mjOBJ_BODY, "cup");
  start_q_ = InverseKinematics(StartCup());
  goal_q_ = InverseKinematics(GoalCup());
}

TabletopScene::~TabletopScene() { mj_deleteModel(model_); }

const mjModel_* TabletopScene::ArmModel() {
  // The arm alone, loaded once and shared read-only (never freed: it lives as long as the process).
  static const mjModel* arm = LoadModelFromString(Mjcf(nullptr));
  return arm;
}

TabletopScene::DataPtr TabletopScene::MakeArmData() { return DataPtr(mj_makeData(ArmModel())); }

Eigen::Vector3d TabletopScene::ArmCupPosition(mjData_* arm_data, const Eigen::Vector3d& q, Eigen::Matrix3d* jacobian) {
  static const int cup_site = mj_name2id(ArmModel(), mjOBJ_SITE, "cup");
  return CupPositionIn(ArmModel(), cup_site, arm_data, q, jacobian);
}

Eigen::Vector3d TabletopScene::CupPosition(mjData_* data, const Eigen::Vector3d& q, Eigen::Matrix3d* jacobian) const {
  return CupPositionIn(model_, cup_site_, data, q, jacobian);
}

TabletopScene::DataPtr TabletopScene::MakeData() const { return DataPtr(mj_makeData(model_)); }

Eigen::Vector3d TabletopScene::CupPositionIn(const mjModel_* model, int cup_site, mjData_* data,
                                             const Eigen::Vector3d& q, Eigen::Matrix3d* jacobian) {
  for (int i = 0; i < 3; ++i) data->qpos[i] = q[i];
  mj_kinematics(model, data);
  const Eigen::Vector3d p(data->site_xpos[3 * cup_site], data->site_xpos[3 * cup_site + 1],
                          data->site_xpos[3 * cup_site + 2]);
  if (jacobian != nullptr) {
    mj_comPos(model, data);  // mj_jac needs the com-based motion dofs
    mjtNum jacp[9];
    mj_jacSite(model, data, jacp, nullptr, cup_site);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) (*jacobian)(r, c) = jacp[3 * r + c];
  }
  return p;
}

int TabletopScene::ObjectBelow(const mjData_* data, const Eigen::Vector3d& point) const {
  const mjtNum from[3] = {point.x(), point.y(), point.z()};
  const mjtNum down[3] = {0.0, 0.0, -1.0};
  const mjtByte objects_only[mjNGROUP] = {1, 0, 0, 0, 0, 0};
  int geom = -1;
  const mjtNum distance = mj_ray(model_, data, from, down, objects_only, 1, cup_body_, &geom);
  if (distance < 0.0 || geom < 0) return -1;
  return geom_object_[geom];
}

int TabletopScene::ObjectBelowCup(mjData_* data, const Eigen::Vector3d& q) const {
  Eigen::Vector3d p = CupPosition(data, q);
  p.z() -= D::kCupHalfHeight + 1e-3;  // from just below the cup's bottom
  return ObjectBelow(data, p);
}

int TabletopScene::Collisions(mjData_* data, const Eigen::Vector3d& q, double tolerance, std::string* what) const {
  for (int i = 0; i < 3; ++i) data->qpos[i] = q[i];
  mj_kinematics(model_, data);
  mj_collision(model_, data);
  int count = 0;
  for (int i = 0; i < data->ncon; ++i) {
    const mjContact& c = data->contact[i];
    if (c.dist >= -tolerance) continue;
    if (count == 0 && what != nullptr) {
      const char* a = mj_id2name(model_, mjOBJ_GEOM, c.geom1);
      const char* b = mj_id2name(model_, mjOBJ_GEOM, c.geom2);
      *what = std::string(a ? a : "?") + "/" + (b ? b : "?");
    }
    ++count;
  }
  return count;
}

}  // namespace cred
