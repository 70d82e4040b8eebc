#include "services/wire/message_validator.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "common/check.h"
#include "services/wire/channels.h"

namespace cred {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

header_t Header(int round = 2) {
  header_t h{};
  h.session_id = "s1";
  h.round = round;
  h.seq = 5;
  h.utime = 1000;
  h.sender = "designer";
  return h;
}

trajectory_t Trajectory3() {
  trajectory_t t{};
  t.num_features = 3;
  t.features = {0.1, 0.2, 0.3};
  t.num_points = 2;
  t.x = {0, 1};
  t.y = {0, 1};
  t.num_states = 2;
  t.states = {10, 11};
  t.reached_goal = true;
  return t;
}

belief_t Belief() {
  belief_t m{};
  m.header = Header();
  m.num_samples = 2;
  m.dim = 3;
  m.samples = {{0.5f, 0.5f, 0.5f}, {-0.1f, 0.f, 0.9f}};
  m.mean = {0.2, 0.25, 0.7};
  m.acceptance_rate = 0.3;
  m.effective_sample_size = 150;
  m.num_answers = 2;
  m.sampling_ms = 12;
  return m;
}

plan_request_t Request() {
  plan_request_t m{};
  m.header = Header();
  m.request_id = 17;
  m.worker_id = "w1";
  m.domain = "navigation";
  m.kind = plan_request_t::KIND_EPSILON_GREEDY;
  m.theta_dim = 2;
  m.theta = {0.1, 0.2};
  m.num_weights = 1;
  m.dim = 3;
  m.weights = {{0.1, 0.2, 0.3}};
  m.epsilon = 0.25;
  return m;
}

plan_result_t Result() {
  plan_result_t result{};
  result.header = Header();
  result.request_id = 17;
  result.worker_id = "w1";
  result.num_trajectories = 1;
  result.trajectories = {Trajectory3()};
  result.plan_ms = 2.5;
  return result;
}

round_t Round() {
  round_t m{};
  m.header = Header();
  m.method = "CRED";
  m.theta_dim = 2;
  m.theta = {0.1, 0.2};
  m.num_features = 3;
  m.features_a = {1, 2, 3};
  m.features_b = {3, 2, 1};
  m.belief_mean = {0.1, 0.1, 0.1};
  m.info_gain = 0.5;
  m.answer = -1;
  m.has_accuracy = true;
  m.accuracy = 0.9;
  m.wall_ms = 100;
  return m;
}

session_start_t Start() {
  session_start_t m{};
  m.header = Header(0);
  m.domain = "navigation";
  m.method = "CRED";
  m.config_json = R"({"rounds": 10})";
  m.num_rounds = 10;
  m.num_features = 3;
  m.feature_names = {"length", "grass", "asphalt"};
  m.feature_units = std::vector<std::string>(m.feature_names.size());
  m.theta_dim = 2;
  m.has_true_w = true;
  m.true_w = {-0.5, -0.5, -0.7};
  return m;
}

MessageValidator::Options Expect() {
  MessageValidator::Options o;
  o.session_id = "s1";
  o.feature_dim = 3;
  o.theta_dim = 2;
  o.min_round = 2;
  return o;
}

void ExpectRejected(const std::string& reason, const std::string& fragment) {
  EXPECT_NE(reason.find(fragment), std::string::npos)
      << "reason '" << reason << "' does not mention '" << fragment << "'";
}

TEST(MessageValidatorTest, AcceptsWellFormedMessages) {
  const MessageValidator v(Expect());
  EXPECT_EQ(v.Check(Start()), "");
  EXPECT_EQ(v.Check(Belief()), "");
  EXPECT_EQ(v.Check(Request()), "");
  EXPECT_EQ(v.Check(Round()), "");

  plan_result_t result = Result();
  result.queue_ms = 0.0;
  EXPECT_EQ(v.Check(result), "");

  query_t query{};
  query.header = Header();
  query.method = "CRED";
  query.theta_dim = 2;
  query.theta = {0.5, 0.5};
  query.a = query.b = Trajectory3();
  EXPECT_EQ(v.Check(query), "");

  preference_t pref{};
  pref.header = Header();
  pref.answer = preference_t::PREFER_B;
  pref.source = "simulated";
  EXPECT_EQ(v.Check(pref), "");

  heartbeat_t beat{};  // workers belong to no session and no round
  beat.role = kPlannerWorkerRole;
  beat.header.sender = "w1";
  beat.worker_id = "w1";
  beat.domain = "navigation";
  beat.state = heartbeat_t::STATE_BUSY;
  EXPECT_EQ(v.Check(beat), "");
  beat.plan_url = "udpm://239.255.76.67:7669?ttl=0";
  EXPECT_EQ(v.Check(beat), "");
  beat.plan_url = "memq://";  // another process could never hear it
  ExpectRejected(v.Check(beat), "plan_url");
  beat.plan_url = "";

  session_end_t end{};
  end.header = Header(0);  // session-level: not stale
  end.why = session_end_t::WHY_ABORTED;
  EXPECT_EQ(v.Check(end), "");
}

TEST(MessageValidatorTest, RejectsForeignSessionsAndStaleRounds) {
  MessageValidator v(Expect());
  belief_t foreign = Belief();
  foreign.header.session_id = "s2";
  ExpectRejected(v.Check(foreign), "not ours");
  belief_t stale = Belief();
  stale.header.round = 1;
  ExpectRejected(v.Check(stale), "stale round 1");
  v.set_min_round(1);
  EXPECT_EQ(v.Check(stale), "");
  v.set_session_id("");  // any session
  EXPECT_EQ(v.Check(foreign), "");
  belief_t anonymous = Belief();
  anonymous.header.sender.clear();
  ExpectRejected(v.Check(anonymous), "sender");
}

TEST(MessageValidatorTest, RejectsWrongDimensionsAndNonFiniteValues) {
  const MessageValidator v(Expect());
  belief_t wrong_dim = Belief();
  wrong_dim.dim = 2;
  wrong_dim.samples = {{0, 0}, {0, 0}};
  wrong_dim.mean = {0, 0};
  ExpectRejected(v.Check(wrong_dim), "the session's is 3");

  belief_t nan = Belief();
  nan.samples[1][2] = std::numeric_limits<float>::quiet_NaN();
  ExpectRejected(v.Check(nan), "NaN");

  belief_t outside = Belief();
  outside.samples[0] = {1.f, 1.f, 0.f};
  ExpectRejected(v.Check(outside), "unit ball");

  belief_t inconsistent = Belief();
  inconsistent.samples.pop_back();
  ExpectRejected(v.Check(inconsistent), "samples: count 2");

  round_t bad_round = Round();
  bad_round.theta[0] = kNan;
  ExpectRejected(v.Check(bad_round), "theta");
  bad_round = Round();
  bad_round.answer = 0;
  ExpectRejected(v.Check(bad_round), "answer");
  bad_round = Round();
  bad_round.accuracy = 1.5;
  ExpectRejected(v.Check(bad_round), "accuracy");
  bad_round.has_accuracy = false;  // the value means nothing then
  EXPECT_EQ(v.Check(bad_round), "");

  plan_request_t request = Request();
  request.kind = 7;
  ExpectRejected(v.Check(request), "unknown kind 7");
  request = Request();
  request.epsilon = 1.5;
  ExpectRejected(v.Check(request), "epsilon");
  request = Request();
  request.kind = plan_request_t::KIND_RANDOM_ROLLOUTS;
  request.count = 0;
  ExpectRejected(v.Check(request), "count 0");
  request = Request();
  request.theta_dim = 3;
  request.theta = {0, 0, 0};
  ExpectRejected(v.Check(request), "theta: dimension 3");
  request = Request();
  request.reply_url = "udpm://239.255.76.67:7668?ttl=0";
  EXPECT_EQ(v.Check(request), "");
  for (const char* bad : {"memq://", "file:///tmp/x", "udpm://239.255.76.67:7668 ttl=0"}) {
    request.reply_url = bad;
    ExpectRejected(v.Check(request), "reply_url");
  }
  request.reply_url = "udpm://" + std::string(250, '9');
  ExpectRejected(v.Check(request), "reply_url");

  plan_result_t result = Result();
  result.queue_ms = 4.0;
  EXPECT_EQ(v.Check(result), "");
  for (const double bad : {kNan, -1.0, std::numeric_limits<double>::infinity()}) {
    result.queue_ms = bad;
    ExpectRejected(v.Check(result), "queue_ms");
  }
  result.queue_ms = 4.0;
  result.plan_ms = kNan;
  ExpectRejected(v.Check(result), "plan_ms");
}

TEST(MessageValidatorTest, RejectsOversizedArraysAndBadSessionStarts) {
  MessageValidator::Options options = Expect();
  options.limits.max_samples = 1;
  const MessageValidator v(options);
  ExpectRejected(v.Check(Belief()), "num_samples 2 outside [1, 1]");

  session_start_t start = Start();
  start.config_json = "{rounds: 10";
  ExpectRejected(v.Check(start), "config_json is not valid JSON");
  start = Start();
  start.feature_names[1] = "length";
  ExpectRejected(v.Check(start), "unique");
  start = Start();
  start.true_w = {0, 0, 0};
  ExpectRejected(v.Check(start), "true_w is zero");

  plan_result_t failed{};
  failed.header = Header();
  failed.worker_id = "w1";
  failed.error = "no path";
  EXPECT_EQ(v.Check(failed), "");
  failed.error.clear();
  ExpectRejected(v.Check(failed), "num_trajectories 0");
}

TEST(MessageValidatorTest, AcceptCountsRejections) {
  MessageValidator v(Expect());
  belief_t stale = Belief();
  stale.header.round = 0;
  EXPECT_TRUE(v.Accept(channels::kBelief, Belief()));
  EXPECT_FALSE(v.Accept(channels::kBelief, stale));
  EXPECT_FALSE(v.Accept(channels::kBelief, stale));
  EXPECT_EQ(v.rejected(), 2);
  EXPECT_THROW(v.set_min_round(-1), InvalidArgument);
}

}  // namespace
}  // namespace cred
