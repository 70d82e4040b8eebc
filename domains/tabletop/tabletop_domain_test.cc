#include "domains/tabletop/tabletop_domain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <thread>

#include "common/check.h"

namespace cred {
namespace {

// One domain for the whole suite: loading the VAE and computing ranges once.
const TabletopDomain& Domain() {
  static const TabletopDomain domain{TabletopDomain::Options{}};
  return domain;
}

Eigen::VectorXd W(double fruit, double accessories, double electronics, double length) {
  Eigen::VectorXd w(4);
  w << fruit, accessories, electronics, length;
  return w;
}

TEST(TabletopDomain, DescribesItsSpaces) {
  const TabletopDomain& d = Domain();
  EXPECT_EQ(d.name(), "tabletop");
  EXPECT_EQ(d.parameter_space().dim(), 20);
  EXPECT_EQ(d.feature_names(), (std::vector<std::string>{"fruit", "accessories", "electronics", "length"}));
  EXPECT_NEAR(d.user_study_weights().norm(), 1.0, 1e-12);
  EXPECT_NEAR(d.user_study_weights()[2] / d.user_study_weights()[3], 2.0, 1e-12);
  EXPECT_TRUE(d.parameter_space().Contains(d.default_theta()));
}

TEST(TabletopDomain, DefaultThetaDecodesToTheDocumentedLayout) {
  const TabletopDomain& d = Domain();
  const auto env = d.MakeEnvironment(d.default_theta());
  EXPECT_EQ(d.LayoutOf(*env), d.options().default_layout) << LayoutToString(d.LayoutOf(*env));
  // Another θ is another layout (the VAE's decoder is not constant).
  Eigen::VectorXd theta = d.default_theta();
  theta.head(5).setConstant(2.5);
  EXPECT_NE(d.LayoutOf(*d.MakeEnvironment(theta)), d.options().default_layout);
}

TEST(TabletopDomain, PlansReachTheGoalAndPenalisingElectronicsAvoidsThem) {
  const TabletopDomain& d = Domain();
  const auto env = d.MakeEnvironment(d.default_theta());
  const Trajectory neutral = d.Plan(*env, W(0, 0, 0, -1));
  const Trajectory study = d.Plan(*env, d.user_study_weights());
  for (const Trajectory* t : {&neutral, &study}) {
    EXPECT_TRUE(t->reached_goal) << t->note;
    ASSERT_EQ(t->features.size(), 4);
    EXPECT_GE(t->features[3], 1.24 / 0.24 - 1e-9);  // at least the straight line, in cells
    EXPECT_EQ(t->path.size() * 3, t->states.size());
    EXPECT_LT((t->path.back() - TabletopScene::GoalCup().head<2>()).norm(), 1e-9);
  }
  // The default layout has two electronics on the straight line.
  EXPECT_GT(neutral.features[2], 0.0);
  EXPECT_LT(study.features[2], neutral.features[2]);
  EXPECT_NE(d.Plan(*env, W(1, 1, 1, 0)).features, d.Plan(*env, W(-1, -1, -1, 0)).features);
  // Reproducible, also in another environment object of the same θ.
  EXPECT_EQ(d.Plan(*d.MakeEnvironment(d.default_theta()), W(0, 0, 0, -1)).states, neutral.states);
}

TEST(TabletopDomain, RolloutsAreReproducibleSmoothAndEndAtTheGoal) {
  const TabletopDomain& d = Domain();
  const auto env = d.MakeEnvironment(d.default_theta());
  const std::vector<Trajectory> a = d.RandomRollouts(*env, 4, 7);
  const std::vector<Trajectory> b = d.RandomRollouts(*env, 4, 7);
  ASSERT_EQ(a.size(), 4u);
  int reached = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].features, b[k].features);
    EXPECT_EQ(a[k].states, b[k].states);
    reached += a[k].reached_goal;
    EXPECT_LT((a[k].path.back() - TabletopScene::GoalCup().head<2>()).norm(), 1e-9);
  }
  EXPECT_GE(reached, 3);
  EXPECT_NE(a[0].features, a[1].features);
  EXPECT_NE(d.RandomRollouts(*env, 1, 8)[0].features, a[0].features);

  const Eigen::VectorXd w = d.user_study_weights();
  const Trajectory plan = d.Plan(*env, w);
  EXPECT_EQ(d.EpsilonGreedyRollout(*env, w, 0.0, 3).states, plan.states);
  const Trajectory e1 = d.EpsilonGreedyRollout(*env, w, 0.5, 3);
  EXPECT_EQ(e1.states, d.EpsilonGreedyRollout(*env, w, 0.5, 3).states);
  EXPECT_NE(e1.states, plan.states);
  EXPECT_NE(e1.states, d.EpsilonGreedyRollout(*env, w, 0.5, 4).states);
  // The kept plan gives the rollouts a fresh plan gives (a new domain keeps
  // no plans).
  const TabletopDomain fresh{TabletopDomain::Options{}};
  EXPECT_EQ(fresh.EpsilonGreedyRollout(*fresh.MakeEnvironment(env->theta()), w, 0.5, 3).states, e1.states);
  // Joint limits hold for the noisy rollouts (states are µ-units of q).
  const Eigen::Vector3d lo = TabletopScene::JointLower(), hi = TabletopScene::JointUpper();
  for (size_t i = 0; i < e1.states.size(); ++i) {
    EXPECT_GE(e1.states[i] * 1e-6, lo[i % 3] - 1e-6);
    EXPECT_LE(e1.states[i] * 1e-6, hi[i % 3] + 1e-6);
  }
}

TEST(TabletopDomain, ConcurrentEnvironmentsAndPlansAgreeWithSerialOnes) {
  const TabletopDomain& d = Domain();
  std::vector<Eigen::VectorXd> thetas;
  for (int k = 0; k < 4; ++k)
    thetas.push_back((d.default_theta().array() + 0.4 * k - 0.6).cwiseMax(-3.0).cwiseMin(3.0).matrix());
  std::vector<std::vector<int64_t>> serial, parallel(thetas.size());
  for (const Eigen::VectorXd& theta : thetas)
    serial.push_back(d.Plan(*d.MakeEnvironment(theta), d.user_study_weights()).states);
  std::vector<std::thread> threads;
  for (size_t k = 0; k < thetas.size(); ++k)
    threads.emplace_back([&, k] { parallel[k] = d.Plan(*d.MakeEnvironment(thetas[k]), d.user_study_weights()).states; });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(parallel, serial);
}

TEST(TabletopDomain, FeatureRangesCoverThePlans) {
  const TabletopDomain& d = Domain();
  const FeatureRanges r = d.feature_ranges();
  ASSERT_EQ(r.lower.size(), 4);
  EXPECT_TRUE((r.upper.array() > r.lower.array()).all());
  EXPECT_GE(r.lower.head(3).minCoeff(), 0.0);
  EXPECT_LE(r.upper.head(3).maxCoeff(), d.options().planner.waypoints);  // counts of waypoints
  EXPECT_GE(r.lower[3], 1.24 / 0.24 - 1e-9);
  const Trajectory t = d.Plan(*d.MakeEnvironment(d.default_theta()), d.user_study_weights());
  EXPECT_TRUE((t.features.array() >= r.lower.array()).all() && (t.features.array() <= r.upper.array()).all());
}

TEST(TabletopDomain, PerObjectFeatures) {
  TabletopDomain::Options o;
  o.feature_set = "objects";
  o.range_environments = 1;
  const TabletopDomain d(o);
  EXPECT_EQ(d.feature_dim(), 8);
  EXPECT_EQ(d.feature_names()[1], "laptop");
  EXPECT_EQ(d.user_study_weights().size(), 0);
  const auto env = d.MakeEnvironment(d.default_theta());
  const Trajectory t = d.Plan(*env, Eigen::VectorXd::Unit(8, 7) * -1.0);
  EXPECT_EQ(t.features.size(), 8);
  // Per-object fractions sum to the group fractions of the group domain.
  const Trajectory g = Domain().Plan(*Domain().MakeEnvironment(d.default_theta()), W(0, 0, 0, -1));
  EXPECT_NEAR(t.features.head(7).sum(), g.features.head(3).sum(), 1e-12);
}

TEST(TabletopDomain, DrawsTheTableWithBothTrajectories) {
  const TabletopDomain& d = Domain();
  const auto env = d.MakeEnvironment(d.default_theta());
  const Trajectory a = d.Plan(*env, W(0, 0, 0, -1)), b = d.Plan(*env, d.user_study_weights());
  const std::string svg = d.DrawSvg(*env, {&a, &b});
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("trajectory-A"), std::string::npos);
  EXPECT_NE(svg.find("trajectory-B"), std::string::npos);
  EXPECT_NE(svg.find("piggy"), std::string::npos);
  EXPECT_THROW(d.DrawSvg(*env, {&a, &b, &a}), InvalidArgument);
}

TEST(TabletopDomain, RejectsBadThetaAndW) {
  const TabletopDomain& d = Domain();
  Eigen::VectorXd theta = d.default_theta();
  EXPECT_THROW(d.MakeEnvironment(Eigen::VectorXd::Zero(19)), InvalidArgument);
  theta[3] = 3.5;
  EXPECT_THROW(d.MakeEnvironment(theta), InvalidArgument);
  theta[3] = std::nan("");
  EXPECT_THROW(d.MakeEnvironment(theta), InvalidArgument);
  const auto env = d.MakeEnvironment(d.default_theta());
  EXPECT_THROW(d.Plan(*env, Eigen::VectorXd::Zero(3)), InvalidArgument);
  EXPECT_THROW(d.Plan(*env, W(0, std::nan(""), 0, 0)), InvalidArgument);
  EXPECT_THROW(d.EpsilonGreedyRollout(*env, W(0, 0, 0, -1), 1.5, 0), InvalidArgument);
  EXPECT_THROW(d.RandomRollouts(*env, -1, 0), InvalidArgument);
  TabletopDomain::Options o;
  o.feature_set = "colours";
  EXPECT_THROW(TabletopDomain{o}, InvalidArgument);
  o = {};
  o.vae_path = "/nonexistent/vae.bin";
  EXPECT_THROW(TabletopDomain{o}, InvalidArgument);
}

}  // namespace
}  // namespace cred
