#include "services/wire/messages.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/check.h"
#include "common/plan_job.h"

namespace cred {
namespace {

// Default sizes (DESIGN.md): S = 1000 belief samples, d <= 6 features,
// 10 trajectories of <= 300 path points per plan result.
constexpr int kSamples = 1000;
constexpr int kDim = 6;
constexpr int kTrajectories = 10;
constexpr int kPoints = 300;

header_t Header() {
  header_t h{};
  h.session_id = "session-2026-12-14T11:48:49-navigation-CRED-seed-123456789";
  h.round = 29;
  h.seq = 123456;
  h.utime = 1'800'000'000'000'000;
  h.sender = "planner-worker-hostname-with-a-long-name-12345";
  return h;
}

trajectory_t FullTrajectory() {
  Trajectory t;
  t.features = Eigen::VectorXd::Constant(kDim, 0.5);
  for (int i = 0; i < kPoints; ++i) {
    t.path.emplace_back(-122.27 + 1e-4 * i, 37.80 + 1e-4 * i);
    t.states.push_back(int64_t{5'000'000'000} + i);
  }
  t.reached_goal = true;
  return ToMessage(t);
}

TEST(MessagesTest, DefaultSizeBeliefFitsOneDatagram) {
  belief_t m{};
  m.header = Header();
  m.num_samples = kSamples;
  m.dim = kDim;
  m.samples.assign(kSamples, std::vector<float>(kDim, 0.1f));
  m.mean.assign(kDim, 0.1);
  ASSERT_EQ(CheckShape(m), "");
  EXPECT_LT(m.getEncodedSize(), kDatagramBytes);
}

TEST(MessagesTest, DefaultSizePlanResultFitsOneDatagram) {
  plan_result_t m{};
  m.header = Header();
  m.request_id = 987654321;
  m.worker_id = m.header.sender;
  m.num_trajectories = kTrajectories;
  m.trajectories.assign(kTrajectories, FullTrajectory());
  ASSERT_EQ(CheckShape(m), "");
  EXPECT_LT(m.getEncodedSize(), kDatagramBytes);
}

TEST(MessagesTest, LargestPlanRequestFitsOneDatagram) {
  plan_request_t m{};
  m.header = Header();
  m.worker_id = m.header.sender;
  m.domain = "navigation";
  m.kind = plan_request_t::KIND_OPTIMAL;
  m.theta_dim = 20;  // tabletop's VAE latent, the largest Θ
  m.theta.assign(20, 0.0);
  m.num_weights = kMaxWeightsPerJob;
  m.dim = kDim;
  m.weights.assign(kMaxWeightsPerJob, std::vector<double>(kDim, 0.0));
  ASSERT_EQ(CheckShape(m), "");
  EXPECT_LT(m.getEncodedSize(), kDatagramBytes);
}

TEST(MessagesTest, DefaultSizeQueryAndRoundFitOneDatagram) {
  query_t q{};
  q.header = Header();
  q.method = "MBP-ED";
  q.theta_dim = 20;
  q.theta.assign(20, 0.0);
  q.a = FullTrajectory();
  q.b = FullTrajectory();
  ASSERT_EQ(CheckShape(q), "");
  EXPECT_LT(q.getEncodedSize(), kDatagramBytes);

  round_t r{};
  r.header = Header();
  r.method = "MBP-ED";
  r.theta_dim = 20;
  r.theta.assign(20, 0.0);
  r.num_features = kDim;
  r.features_a.assign(kDim, 0.0);
  r.features_b.assign(kDim, 0.0);
  r.belief_mean.assign(kDim, 0.0);
  ASSERT_EQ(CheckShape(r), "");
  EXPECT_LT(r.getEncodedSize(), kDatagramBytes);
}

TEST(MessagesTest, ShapeCheckFindsCountsThatDisagreeWithArrays) {
  belief_t m{};
  m.num_samples = 2;
  m.dim = 3;
  m.samples = {{0, 0, 0}, {0, 0}};
  m.mean = {0, 0, 0};
  EXPECT_NE(CheckShape(m).find("row 1"), std::string::npos) << CheckShape(m);
  m.samples[1].push_back(0);
  EXPECT_EQ(CheckShape(m), "");
  m.num_samples = -1;
  EXPECT_NE(CheckShape(m).find("negative"), std::string::npos);

  plan_result_t r{};
  r.num_trajectories = 1;
  r.trajectories.push_back(FullTrajectory());
  r.trajectories[0].x.pop_back();
  EXPECT_NE(CheckShape(r).find("trajectories[0].x"), std::string::npos) << CheckShape(r);
}

TEST(MessagesTest, TrajectoryRoundTripKeepsFeaturesAndStatesExactly) {
  Trajectory t;
  t.features = Eigen::Vector3d(0.1, -2.0 / 3.0, 1e-300);
  t.path = {{1.25, -2.5}, {3.0, 4.0}};
  t.states = {int64_t{1} << 40, -7};
  t.reached_goal = false;
  t.note = "no path to the goal";
  const Trajectory back = FromMessage(ToMessage(t));
  EXPECT_EQ(back.features, t.features);
  EXPECT_EQ(back.states, t.states);
  ASSERT_EQ(back.path.size(), 2u);
  EXPECT_EQ(back.path[1], Eigen::Vector2d(3.0, 4.0));
  EXPECT_FALSE(back.reached_goal);
  EXPECT_EQ(back.note, t.note);
}

TEST(MessagesTest, OversizedArraysAreRefused) {
  Trajectory t;
  t.features = Eigen::VectorXd::Zero(2);
  t.states.assign(kMaxMessageCount + 1, 0);
  EXPECT_THROW(ToMessage(t), InvalidArgument);
  trajectory_t m = ToMessage(Trajectory{Eigen::VectorXd::Zero(2), {}, {}, true, ""});
  m.num_states = 3;
  EXPECT_THROW(FromMessage(m), InvalidArgument);
}

TEST(MessagesTest, HeaderStamperCountsUp) {
  HeaderStamper stamper("designer");
  const header_t a = stamper.Make("s", 0);
  const header_t b = stamper.Make("s", 1);
  EXPECT_EQ(a.seq, 0);
  EXPECT_EQ(b.seq, 1);
  EXPECT_EQ(b.round, 1);
  EXPECT_EQ(b.sender, "designer");
  EXPECT_GE(b.utime, a.utime);
  EXPECT_GT(a.utime, 1'600'000'000'000'000);
  EXPECT_THROW(HeaderStamper(""), InvalidArgument);
}

}  // namespace
}  // namespace cred
