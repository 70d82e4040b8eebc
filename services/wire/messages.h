#pragma once
// The CRED message types (generated from lcmtypes/*.lcm) and what every
// service does with them besides sending: stamping headers, converting to and
// from the core structs, and checking that a message's array counts agree
// with its arrays before it is encoded (lcm-gen's encoder trusts the counts
// and would read past a shorter vector).
//
// Value-initialise messages you build (`belief_t belief{};`): lcm-gen's types
// have no constructor, so their numbers are otherwise indeterminate.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "common/domain.h"
#include "lcmtypes/cred/ack_t.hpp"
#include "lcmtypes/cred/belief_t.hpp"
#include "lcmtypes/cred/header_t.hpp"
#include "lcmtypes/cred/heartbeat_t.hpp"
#include "lcmtypes/cred/history_t.hpp"
#include "lcmtypes/cred/plan_request_t.hpp"
#include "lcmtypes/cred/plan_result_t.hpp"
#include "lcmtypes/cred/preference_t.hpp"
#include "lcmtypes/cred/query_t.hpp"
#include "lcmtypes/cred/round_t.hpp"
#include "lcmtypes/cred/session_end_t.hpp"
#include "lcmtypes/cred/session_start_t.hpp"
#include "lcmtypes/cred/trajectory_t.hpp"

namespace cred {

// A message that encodes to fewer bytes travels in one UDP datagram on udpm;
// a larger one is fragmented and lost whole if any fragment is lost.
inline constexpr int kDatagramBytes = 65000;
// Array counts in the CRED types are int16_t.
inline constexpr int kMaxMessageCount = 32767;

// The senders whose messages each role accepts (docs/security.md): only the
// designer announces, queries, closes rounds and ends sessions; only the
// collector answers; only the sampler publishes beliefs; only the recorder
// acknowledges. Planner workers speak under their worker ids.
inline constexpr char kDesignerSender[] = "designer";
inline constexpr char kBeliefSamplerSender[] = "belief-sampler";
inline constexpr char kCollectorSender[] = "preference-collector";
inline constexpr char kRecorderSender[] = "recorder";

// The roles services announce in their heartbeats (heartbeat_t::role).
inline constexpr char kPlannerWorkerRole[] = "planner-worker";
inline constexpr char kBeliefSamplerRole[] = "belief-sampler";
inline constexpr char kPreferenceCollectorRole[] = "preference-collector";
inline constexpr char kRecorderRole[] = "recorder";

// Microseconds since the Unix epoch (the LCM convention for utime).
int64_t NowUtime();

// A random number for this process (drawn once), so receivers can tell a
// restarted process from the one before it under the same name.
int64_t ProcessInstance();

// Makes headers for one sender: seq counts up from 0, utime is the current
// time, instance is ProcessInstance(). Thread-safe.
class HeaderStamper {
 public:
  explicit HeaderStamper(std::string sender);
  header_t Make(const std::string& session_id, int32_t round);
  const std::string& sender() const { return sender_; }
  int64_t instance() const { return instance_; }

 private:
  std::string sender_;
  int64_t instance_;
  std::atomic<int64_t> next_seq_{0};
};

// "" when every array count of the message is non-negative and equals the
// size of its array (recursively), else what disagrees.
std::string CheckShape(const header_t& message);
std::string CheckShape(const session_start_t& message);
std::string CheckShape(const belief_t& message);
std::string CheckShape(const plan_request_t& message);
std::string CheckShape(const trajectory_t& message);
std::string CheckShape(const plan_result_t& message);
std::string CheckShape(const query_t& message);
std::string CheckShape(const preference_t& message);
std::string CheckShape(const heartbeat_t& message);
std::string CheckShape(const round_t& message);
std::string CheckShape(const session_end_t& message);
std::string CheckShape(const ack_t& message);
std::string CheckShape(const history_t& message);

// "" when lcm-gen's decoder of the type named type_name (T::getTypeName())
// can run on the `size` bytes after its type fingerprint, else why not: every
// array count it sizes an array by is non-negative, every string length is at
// least 1 and within the bytes, nothing is truncated. lcm-gen 1.3.1 checks a
// string's length only against the bytes left, so a length of INT32_MIN made
// it copy 2 GB from past the buffer: one datagram crashed any service.
// DecodeMessage (transport.h) checks this before decoding.
std::string CheckEncoding(const std::string& type_name, const uint8_t* data, size_t size);

// n as an array count; throws InvalidArgument naming `what` when n exceeds
// kMaxMessageCount.
int16_t MessageCount(size_t n, const char* what);

std::vector<double> ToStdVector(const Eigen::VectorXd& v);
Eigen::VectorXd ToEigen(const std::vector<double>& v);

// The path is narrowed to float32 (drawing precision); features and states
// are kept exactly. Throws InvalidArgument when a size exceeds
// kMaxMessageCount.
trajectory_t ToMessage(const Trajectory& trajectory);
// Throws InvalidArgument when the message's shape is inconsistent.
Trajectory FromMessage(const trajectory_t& message);

}  // namespace cred
