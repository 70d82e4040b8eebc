#pragma once
// The tabletop scene in MuJoCo 2.2 (DESIGN.md §6): a table, a 4 × 4 grid of
// cells with the seven objects of a TabletopLayout, and a SCARA arm carrying a
// cup of coffee from a start on the left of the grid to a goal on its right.
//
// World frame: metres, z up, the table top at z = 0, the robot's base at the
// origin just in front of the table's near edge. x points to the robot's
// right, y away from it; grid row r spans y ∈ [kGridY0 + r·kCell, … + kCell]
// (row 0 nearest the robot), column c spans x ∈ [kGridX0 + c·kCell, … + kCell].
//
// The arm is a SCARA (three joints): q0 shoulder yaw and q1 elbow yaw about
// vertical axes, links of kLink m at height kLinkHeight, and q2 a vertical
// slide (the quill) from whose lower end the cup hangs. A SCARA keeps the cup
// upright for any q, which is what carrying coffee needs, and the cup's
// position determines q up to the elbow branch; the scene uses the branch
// with q1 > 0 throughout (InverseKinematics).
//
// Every object is one or more MuJoCo primitives (boxes, cylinders, spheres,
// capsules) attached to the world body; geoms are in group 0 (objects),
// 1 (arm) and 2 (table, floor). Contacts are generated only between the arm and
// the rest (contype/conaffinity), so mj_collision reports exactly the arm's
// collisions.

#include <Eigen/Core>
#include <array>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "domains/tabletop/layout.h"

struct mjModel_;
struct mjData_;

namespace cred {

// Fixed dimensions of the scene (metres, radians).
struct TabletopDimensions {
  static constexpr double kCell = 0.24;    // grid cell side
  static constexpr double kGridX0 = -0.48;  // grid's left edge (x of column 0's left side)
  static constexpr double kGridY0 = 0.30;   // grid's near edge (y of row 0's near side)
  static constexpr double kTableXMin = -0.80, kTableXMax = 0.80;
  static constexpr double kTableYMin = 0.15, kTableYMax = 1.45;
  static constexpr double kTableHeight = 0.75;  // top above the floor
  static constexpr double kLink = 0.75;         // both SCARA links
  static constexpr double kLinkHeight = 0.55;   // shoulder height above the table
  // Cup centre height with the quill fully up (q2 = 0); q2 ∈ [kSlideMin, 0] lowers it.
  static constexpr double kCupTopHeight = 0.45;
  static constexpr double kSlideMin = -0.40;
  static constexpr double kCupRadius = 0.04, kCupHalfHeight = 0.045;
  // Start and goal of the cup's centre: left and right of the grid on the
  // centre line of row 2, the cup's bottom 4.5 cm above the table.
  static constexpr double kStartX = -0.62, kGoalX = 0.62, kEndpointY = 0.90, kEndpointZ = 0.09;
};

// One convex MuJoCo primitive, in world coordinates. size follows MJCF: box
// half sizes; cylinder (radius, half height); sphere (radius); capsule
// (radius, half length); unused entries 0. The local z axis is the cylinder's
// and capsule's axis.
struct TabletopPrimitive {
  enum class Shape { kBox, kCylinder, kSphere, kCapsule };
  Shape shape = Shape::kBox;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();  // local → world
  Eigen::Vector3d size = Eigen::Vector3d::Zero();

  // Signed distance from p to the surface (negative inside).
  double SignedDistance(const Eigen::Vector3d& p) const;
  // Radius of a sphere about pos that contains the primitive.
  double BoundingRadius() const;
  // Whether the top-down projection of the primitive contains (x, y).
  bool FootprintContains(const Eigen::Vector2d& xy) const;
};

// An object placed on the table.
struct TabletopPlacedObject {
  int object = 0;                                   // TabletopObject index
  std::vector<TabletopPrimitive> parts;             // world coordinates
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // its cell's centre
  // Axis-aligned bounding rectangle of the footprint: centre and half sizes.
  Eigen::Vector2d footprint_centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d footprint_half = Eigen::Vector2d::Zero();
  bool FootprintContains(const Eigen::Vector2d& xy) const;
};

// The parts of an object centred at the origin of its cell (z = 0 the table
// top), with a plausible size and shape: fruit an apple and an orange; laptop
// an open 22 × 16 cm netbook (base and screen tilted back 15°); phone a slab;
// glasses folded (two lenses and a bridge); headphones two ear cups and a band;
// camera a body and a lens pointing at the robot; piggy bank a capsule body on
// four legs with a snout. Every footprint fits inside its 24 cm cell.
std::vector<TabletopPrimitive> TabletopObjectParts(TabletopObject object);
// The shape the SVG draws for an object's footprint: "box", "cylinder" or "ellipsoid".
std::string TabletopObjectDrawShape(TabletopObject object);

// Centre (x, y) of grid cell `cell` (row-major, layout.h).
Eigen::Vector2d TabletopCellCentre(int cell);

class TabletopScene {
 public:
  // mjData with its own lifetime: each planning call makes its own (mjData is
  // not thread-safe; the mjModel is shared read-only).
  struct DataDeleter {
    void operator()(mjData_* d) const;
  };
  using DataPtr = std::unique_ptr<mjData_, DataDeleter>;

  // Builds the MJCF of the layout and loads it from memory (a MuJoCo VFS).
  // Throws InvalidArgument on an invalid layout.
  explicit TabletopScene(const TabletopLayout& layout);
  ~TabletopScene();
  TabletopScene(const TabletopScene&) = delete;
  TabletopScene& operator=(const TabletopScene&) = delete;

  // The MJCF of a layout (the scene above), a self-contained document.
  static std::string MakeMjcf(const TabletopLayout& layout);
  // Loads an MJCF document from memory. Throws InvalidArgument with MuJoCo's
  // message when it does not parse or compile. The caller owns the model
  // (mj_deleteModel). The first call installs process-wide MuJoCo handlers:
  // engine errors (mju_error) throw InvalidArgument instead of exiting, and
  // warnings go to stderr rather than MUJOCO_LOG.TXT. Loads are serialised
  // (MuJoCo's compiler swaps the global handlers while it runs).
  static mjModel_* LoadModelFromString(const std::string& mjcf);

  const TabletopLayout& layout() const { return layout_; }
  const std::string& mjcf() const { return mjcf_; }
  const mjModel_* model() const { return model_; }
  DataPtr MakeData() const;

  const std::vector<TabletopPlacedObject>& objects() const { return objects_; }
  // Objects' parts and the table top, each with its object index (-1: table).
  const std::vector<TabletopPrimitive>& obstacles() const { return obstacles_; }
  const std::vector<int>& obstacle_object() const { return obstacle_object_; }
  // BoundingRadius() of each obstacle, precomputed for the planner's pruning.
  const std::vector<double>& obstacle_radius() const { return obstacle_radius_; }

  // Joint limits (q0, q1 radians; q2 metres).
  static Eigen::Vector3d JointLower();
  static Eigen::Vector3d JointUpper();
  // The joint configuration that puts the cup's centre at `cup` (elbow branch
  // q1 > 0; closed form). Throws InvalidArgument when `cup` is out of reach or
  // the result violates a joint limit.
  static Eigen::Vector3d InverseKinematics(const Eigen::Vector3d& cup);
  static Eigen::Vector3d StartCup();
  static Eigen::Vector3d GoalCup();
  Eigen::Vector3d start_q() const { return start_q_; }
  Eigen::Vector3d goal_q() const { return goal_q_; }

  // Cup centre (world) at q, by MuJoCo's kinematics; if jacobian is given,
  // also d(cup)/dq (3 × 3, mj_jacSite).
  Eigen::Vector3d CupPosition(mjData_* data, const Eigen::Vector3d& q,
                              Eigen::Matrix3d* jacobian = nullptr) const;
  // The same for the arm alone (a MuJoCo model without table and objects,
  // shared by all scenes): the planner's many kinematics calls are cheaper
  // without the scene's static geoms. arm_data from MakeArmData().
  static Eigen::Vector3d ArmCupPosition(mjData_* arm_data, const Eigen::Vector3d& q,
                                        Eigen::Matrix3d* jacobian = nullptr);
  static DataPtr MakeArmData();
  static const mjModel_* ArmModel();

  // The object under a point: mj_ray straight down from `point`, seeing only
  // the objects' geoms (group 0) and excluding the cup's body. Returns the
  // TabletopObject index, or -1 when the ray hits none (the table or nothing).
  // Needs data's geom poses (any kinematics call on data, e.g. CupPosition).
  int ObjectBelow(const mjData_* data, const Eigen::Vector3d& point) const;
  // ObjectBelow the cup's bottom at q.
  int ObjectBelowCup(mjData_* data, const Eigen::Vector3d& q) const;
  // MuJoCo's contacts of the arm with the objects, table or floor at q that
  // penetrate deeper than `tolerance` metres. Returns their number; if what is
  // given, names the first pair ("cup/laptop_1").
  int Collisions(mjData_* data, const Eigen::Vector3d& q, double tolerance = 1e-4,
                 std::string* what = nullptr) const;

  // The TabletopObject of a geom id, -1 for the arm, the table and the floor.
  int ObjectOfGeom(int geom) const { return geom_object_[geom]; }

 private:
  static std::string Mjcf(const TabletopLayout* layout);  // null: the arm alone
  static void AppendTableAndObjects(const TabletopLayout& layout, std::ostringstream* out);
  static void AppendArm(std::ostringstream* out);
  static Eigen::Vector3d CupPositionIn(const mjModel_* model, int cup_site, mjData_* data, const Eigen::Vector3d& q,
                                       Eigen::Matrix3d* jacobian);

  TabletopLayout layout_;
  std::string mjcf_;
  mjModel_* model_ = nullptr;
  std::vector<TabletopPlacedObject> objects_;
  std::vector<TabletopPrimitive> obstacles_;
  std::vector<int> obstacle_object_;
  std::vector<double> obstacle_radius_;
  std::vector<int> geom_object_;
  int cup_site_ = -1;
  int cup_body_ = -1;
  Eigen::Vector3d start_q_, goal_q_;
};

}  // namespace cred
