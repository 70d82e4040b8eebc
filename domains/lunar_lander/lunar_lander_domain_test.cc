#include "domains/lunar_lander/lunar_lander_domain.h"

#include <gtest/gtest.h>

#include <thread>

#include "common/check.h"
#include "common/planning_backend.h"
#include "common/query_generator.h"

namespace cred {
namespace {

const LunarLanderDomain& Domain() {
  static const LunarLanderDomain domain{LunarLanderDomain::Options{}};
  return domain;
}

TEST(LunarLanderDomain, ExposesWindPowerAndTheTwoDescentFeatures) {
  const LunarLanderDomain& d = Domain();
  EXPECT_EQ(d.name(), "lunar-lander");
  EXPECT_EQ(d.feature_names(), (std::vector<std::string>{"vertical_speed", "horizontal_position"}));
  EXPECT_EQ(d.parameter_space().dim(), 1);
  EXPECT_EQ(d.parameter_space().lower[0], 1.0);
  EXPECT_EQ(d.parameter_space().upper[0], 20.0);
  EXPECT_TRUE(d.parameter_space().Contains(d.default_theta()));
  EXPECT_EQ(d.user_study_weights().size(), 0);
  EXPECT_THROW(d.MakeEnvironment(Eigen::VectorXd::Constant(1, 0.5)), InvalidArgument);
  EXPECT_THROW(d.MakeEnvironment(Eigen::VectorXd::Constant(2, 5.0)), InvalidArgument);
  const auto env = d.MakeEnvironment(d.default_theta());
  EXPECT_THROW(d.Plan(*env, Eigen::VectorXd::Zero(3)), InvalidArgument);
  EXPECT_THROW(d.EpsilonGreedyRollout(*env, Eigen::Vector2d(1, 0), 1.5, 0), InvalidArgument);
}

TEST(LunarLanderDomain, PlansLandOnThePadAndAreThreadSafe) {
  const LunarLanderDomain& d = Domain();
  const auto env = d.MakeEnvironment(Eigen::VectorXd::Constant(1, 14.0));
  const Eigen::Vector2d w(-0.6, 0.8);
  const Trajectory t = d.Plan(*env, w);
  ASSERT_TRUE(t.reached_goal) << t.note;
  EXPECT_TRUE(t.note.empty());
  const Eigen::Vector2d end = t.path.back();
  EXPECT_GE(end.x(), d.terrain().helipad_x1);
  EXPECT_LE(end.x(), d.terrain().helipad_x2);
  Trajectory other;
  std::thread worker([&] { other = d.Plan(*env, w); });
  const Trajectory again = d.Plan(*env, w);
  worker.join();
  EXPECT_EQ(again.features, t.features);
  EXPECT_EQ(other.features, t.features);
}

TEST(LunarLanderDomain, RolloutsAreReproducibleAndVaried) {
  const LunarLanderDomain& d = Domain();
  const auto env = d.MakeEnvironment(d.default_theta());
  const std::vector<Trajectory> a = d.RandomRollouts(*env, 4, 3), b = d.RandomRollouts(*env, 4, 3);
  ASSERT_EQ(a.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a[i].features, b[i].features);
  EXPECT_NE(a[0].features, a[1].features);
  const Trajectory greedy = d.EpsilonGreedyRollout(*env, Eigen::Vector2d(0, 1), 0.0, 5);
  EXPECT_EQ(greedy.features, d.Plan(*env, Eigen::Vector2d(0, 1)).features);
  const Trajectory noisy = d.EpsilonGreedyRollout(*env, Eigen::Vector2d(0, 1), 0.3, 5);
  EXPECT_NE(noisy.features, greedy.features);
  // The kept plan gives the rollouts a fresh plan gives (a new domain has no
  // plans kept), for this and for other seeds and winds.
  const LunarLanderDomain fresh{LunarLanderDomain::Options{}};
  for (double wind : {10.0, 3.0}) {
    const auto e = d.MakeEnvironment(Eigen::VectorXd::Constant(1, wind));
    const Trajectory first = d.EpsilonGreedyRollout(*e, Eigen::Vector2d(0.6, -0.8), 0.3, 11);
    const Trajectory again = d.EpsilonGreedyRollout(*e, Eigen::Vector2d(0.6, -0.8), 0.3, 11);
    const Trajectory other = fresh.EpsilonGreedyRollout(*fresh.MakeEnvironment(e->theta()),
                                                        Eigen::Vector2d(0.6, -0.8), 0.3, 11);
    EXPECT_EQ(first.features, again.features);
    EXPECT_EQ(first.features, other.features);
    EXPECT_EQ(first.path, other.path);
  }
}

TEST(LunarLanderDomain, DrawsTerrainPadWindAndBothTrajectories) {
  const LunarLanderDomain& d = Domain();
  const auto env = d.MakeEnvironment(d.default_theta());
  const Trajectory a = d.Plan(*env, Eigen::Vector2d(0, 1));
  const Trajectory b = d.Plan(*env, Eigen::Vector2d(0, -1));
  const std::string svg = d.DrawSvg(*env, {&a, &b});
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("wind power 10"), std::string::npos);
  EXPECT_NE(svg.find("#4d9dff"), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
}

TEST(LunarLanderDomain, WorksThroughTheDesigner) {
  const LunarLanderDomain& d = Domain();
  LocalPlanningBackend backend(d);
  Belief belief;
  belief.samples.resize(40, 2);
  for (int i = 0; i < 40; ++i) {
    const double a = 6.283185307179586 * i / 40;
    belief.samples.row(i) << std::cos(a), std::sin(a);
  }
  belief.samples *= 0.9;
  belief.mean = belief.samples.colwise().mean();
  QueryGenerator::Options o;
  o.method = Method::kCred;
  o.environment_evaluations = 3;
  o.num_candidate_weights = 20;
  o.num_diverse_weights = 4;
  o.seed = 2;
  QueryGenerator generator(d, backend, o);
  const Query q = generator.Generate(belief, 1);
  EXPECT_TRUE(d.parameter_space().Contains(q.theta));
  EXPECT_TRUE(q.a.reached_goal && q.b.reached_goal);
  EXPECT_GT(q.info_gain, 0.05);
  EXPECT_NE(q.a.features, q.b.features);
}

}  // namespace
}  // namespace cred
