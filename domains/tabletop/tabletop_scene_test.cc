#include "domains/tabletop/tabletop_scene.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <random>

#include "common/check.h"

namespace cred {
namespace {

using D = TabletopDimensions;

TabletopLayout FirstRowsLayout() {
  TabletopLayout layout;
  for (int o = 0; o < kTabletopObjects; ++o) layout.cell[o] = o;
  return layout;
}

TEST(TabletopScene, ModelLoadsAndStepsWithAFiniteState) {
  const TabletopScene scene(RandomLayout(3));
  const mjModel* m = scene.model();
  EXPECT_EQ(m->njnt, 3);
  EXPECT_EQ(m->nu, 3);
  auto data = scene.MakeData();
  mjData* d = data.get();
  for (int i = 0; i < 3; ++i) {
    d->qpos[i] = scene.start_q()[i];
    d->ctrl[i] = scene.goal_q()[i];  // the servos drive the arm towards the goal
  }
  for (int k = 0; k < 400; ++k) mj_step(m, d);
  for (int i = 0; i < m->nq; ++i) EXPECT_TRUE(std::isfinite(d->qpos[i]));
  for (int i = 0; i < m->nv; ++i) EXPECT_TRUE(std::isfinite(d->qvel[i]));
  // It moved towards the goal.
  EXPECT_LT(std::abs(d->qpos[0] - scene.goal_q()[0]), std::abs(scene.start_q()[0] - scene.goal_q()[0]));
}

TEST(TabletopScene, EveryObjectHasGeomsAndFitsItsCell) {
  const TabletopScene scene(FirstRowsLayout());
  std::vector<int> geoms(kTabletopObjects, 0);
  for (int g = 0; g < scene.model()->ngeom; ++g)
    if (scene.ObjectOfGeom(g) >= 0) ++geoms[scene.ObjectOfGeom(g)];
  for (int o = 0; o < kTabletopObjects; ++o) {
    EXPECT_EQ(geoms[o], static_cast<int>(scene.objects()[o].parts.size())) << TabletopObjectNames()[o];
    const TabletopPlacedObject& placed = scene.objects()[o];
    const Eigen::Vector2d lo = placed.footprint_centre - placed.footprint_half;
    const Eigen::Vector2d hi = placed.footprint_centre + placed.footprint_half;
    EXPECT_TRUE((lo.array() >= placed.centre.array() - D::kCell / 2).all()) << TabletopObjectNames()[o];
    EXPECT_TRUE((hi.array() <= placed.centre.array() + D::kCell / 2).all()) << TabletopObjectNames()[o];
    EXPECT_GT(placed.footprint_half.minCoeff(), 0.02) << TabletopObjectNames()[o];
  }
}

TEST(TabletopScene, InverseKinematicsAgreesWithMujocoAndJacobianWithFiniteDifferences) {
  const TabletopScene scene(RandomLayout(5));
  auto data = scene.MakeData();
  for (const Eigen::Vector3d& cup : {TabletopScene::StartCup(), TabletopScene::GoalCup(),
                                     Eigen::Vector3d(0.1, 1.3, 0.3), Eigen::Vector3d(-0.3, 0.4, 0.2)}) {
    const Eigen::Vector3d q = TabletopScene::InverseKinematics(cup);
    Eigen::Matrix3d jacobian;
    EXPECT_LT((scene.CupPosition(data.get(), q, &jacobian) - cup).norm(), 1e-9);
    for (int j = 0; j < 3; ++j) {
      const double h = 1e-6;
      Eigen::Vector3d qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Eigen::Vector3d fd =
          (scene.CupPosition(data.get(), qp) - scene.CupPosition(data.get(), qm)) / (2 * h);
      EXPECT_LT((fd - jacobian.col(j)).norm(), 1e-6) << "joint " << j;
    }
  }
  // The arm-only model the planner uses has the same kinematics.
  auto arm = TabletopScene::MakeArmData();
  const Eigen::Vector3d q(0.3, 1.2, -0.1);
  Eigen::Matrix3d j_scene, j_arm;
  EXPECT_LT((scene.CupPosition(data.get(), q, &j_scene) - TabletopScene::ArmCupPosition(arm.get(), q, &j_arm)).norm(),
            1e-12);
  EXPECT_LT((j_scene - j_arm).norm(), 1e-12);
  EXPECT_THROW(TabletopScene::InverseKinematics(Eigen::Vector3d(0, 2.0, 0.2)), InvalidArgument);
  EXPECT_THROW(TabletopScene::InverseKinematics(Eigen::Vector3d(0, 1.0, 0.9)), InvalidArgument);
}

// Points sampled over the grid: the ray cast down from above sees an object
// exactly where the object's footprint is, away from footprint edges (the
// footprint is computed from the primitives, the ray by MuJoCo).
TEST(TabletopScene, RayCastHoverAgreesWithEveryObjectsFootprint) {
  for (uint64_t seed : {1u, 2u}) {
    const TabletopScene scene(RandomLayout(seed));
    auto data = scene.MakeData();
    scene.CupPosition(data.get(), scene.start_q());
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-0.5 * D::kCell, 0.5 * D::kCell);
    std::vector<int> inside(kTabletopObjects, 0);
    int outside = 0;
    for (int k = 0; k < 7000; ++k) {
      // Points in the objects' cells, and in between.
      const Eigen::Vector2d xy = scene.objects()[k % kTabletopObjects].centre + 1.2 * Eigen::Vector2d(u(rng), u(rng));
      int expected = -1;
      bool near_edge = false;
      for (const TabletopPlacedObject& o : scene.objects()) {
        if (o.FootprintContains(xy)) expected = o.object;
        // Skip points within 2 mm of an edge: inside one way, outside another.
        for (const Eigen::Vector2d& d : {Eigen::Vector2d(0.002, 0), Eigen::Vector2d(-0.002, 0),
                                         Eigen::Vector2d(0, 0.002), Eigen::Vector2d(0, -0.002)})
          if (o.FootprintContains(xy + d) != o.FootprintContains(xy)) near_edge = true;
      }
      if (near_edge) continue;
      const int seen = scene.ObjectBelow(data.get(), Eigen::Vector3d(xy.x(), xy.y(), 0.5));
      ASSERT_EQ(seen, expected) << "at (" << xy.transpose() << ") in " << LayoutToString(scene.layout());
      if (expected >= 0) ++inside[expected];
      else ++outside;
    }
    for (int o = 0; o < kTabletopObjects; ++o) EXPECT_GT(inside[o], 30) << TabletopObjectNames()[o];
    EXPECT_GT(outside, 300);
  }
}

TEST(TabletopScene, RayFromTheCupIgnoresTheArmAndSeesTheObjectBelow) {
  const TabletopScene scene(FirstRowsLayout());
  auto data = scene.MakeData();
  for (int o = 0; o < kTabletopObjects; ++o) {
    // The centre of the object's first part (a bounding-box centre may fall in a gap between parts).
    const Eigen::Vector2d xy = scene.objects()[o].parts[0].pos.head<2>();
    const Eigen::Vector3d q = TabletopScene::InverseKinematics(Eigen::Vector3d(xy.x(), xy.y(), 0.35));
    EXPECT_EQ(scene.ObjectBelowCup(data.get(), q), o) << TabletopObjectNames()[o];
  }
  EXPECT_EQ(scene.ObjectBelowCup(data.get(), scene.start_q()), -1);
}

TEST(TabletopScene, ContactsReportTheArmTouchingAnObjectOrTheTable) {
  const TabletopScene scene(FirstRowsLayout());
  auto data = scene.MakeData();
  std::string what;
  EXPECT_EQ(scene.Collisions(data.get(), scene.start_q(), 1e-4, &what), 0) << what;
  EXPECT_EQ(scene.Collisions(data.get(), scene.goal_q()), 0);
  // The cup lowered into the laptop.
  const Eigen::Vector2d laptop = scene.objects()[static_cast<int>(TabletopObject::kLaptop)].centre;
  Eigen::Vector3d q = TabletopScene::InverseKinematics(Eigen::Vector3d(laptop.x(), laptop.y(), 0.05));
  EXPECT_GT(scene.Collisions(data.get(), q, 1e-4, &what), 0);
  EXPECT_NE(what.find("laptop"), std::string::npos) << what;
  // The quill's lower limit keeps the cup just above the table where there is no object.
  q = TabletopScene::InverseKinematics(Eigen::Vector3d(0.0, 0.2, 0.06));
  q[2] = TabletopScene::JointLower()[2];
  EXPECT_EQ(scene.Collisions(data.get(), q, 1e-4, &what), 0) << what;
}

TEST(TabletopScene, SignedDistancesOfPrimitives) {
  TabletopPrimitive box;
  box.size = Eigen::Vector3d(0.1, 0.2, 0.3);
  EXPECT_NEAR(box.SignedDistance(Eigen::Vector3d(0.3, 0, 0)), 0.2, 1e-12);
  EXPECT_NEAR(box.SignedDistance(Eigen::Vector3d(0.05, 0, 0)), -0.05, 1e-12);
  TabletopPrimitive cylinder;
  cylinder.shape = TabletopPrimitive::Shape::kCylinder;
  cylinder.size = Eigen::Vector3d(0.1, 0.2, 0);
  EXPECT_NEAR(cylinder.SignedDistance(Eigen::Vector3d(0, 0.4, 0)), 0.3, 1e-12);
  EXPECT_NEAR(cylinder.SignedDistance(Eigen::Vector3d(0, 0, 0.5)), 0.3, 1e-12);
  EXPECT_TRUE(cylinder.FootprintContains(Eigen::Vector2d(0.07, 0.07)));
  EXPECT_FALSE(cylinder.FootprintContains(Eigen::Vector2d(0.08, 0.08)));
}

TEST(TabletopScene, BadMjcfBecomesInvalidArgumentWithMujocosMessage) {
  try {
    mjModel* m = TabletopScene::LoadModelFromString("<mujoco><worldbody><geom type=\"sphere\"/></worldbody>");
    mj_deleteModel(m);
    FAIL() << "loaded a truncated document";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("MuJoCo"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TabletopScene::LoadModelFromString("<mujoco><worldbody><geom type=\"nonsense\"/></worldbody></mujoco>"),
               InvalidArgument);
  TabletopLayout bad = FirstRowsLayout();
  bad.cell[1] = bad.cell[0];
  EXPECT_THROW(TabletopScene scene(bad), InvalidArgument);
}

TEST(TabletopScene, MujocoEngineErrorsThrowInsteadOfExiting) {
  TabletopScene scene(FirstRowsLayout());  // installs the handlers
  EXPECT_THROW(mju_error("deliberate"), InvalidArgument);
}

}  // namespace
}  // namespace cred
