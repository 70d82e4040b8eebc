#pragma once
// The LCM channels of the CRED pipeline. One message type per channel; the
// comment names it (lcmtypes/cred_<type>.lcm).

#include <array>

namespace cred::channels {

inline constexpr char kSessionStart[] = "CRED_SESSION_START";  // session_start_t
inline constexpr char kBelief[] = "CRED_BELIEF";                // belief_t
inline constexpr char kPlanRequest[] = "CRED_PLAN_REQUEST";     // plan_request_t
inline constexpr char kPlanResult[] = "CRED_PLAN_RESULT";       // plan_result_t
inline constexpr char kQuery[] = "CRED_QUERY";                  // query_t
inline constexpr char kPreference[] = "CRED_PREFERENCE";        // preference_t
inline constexpr char kHeartbeat[] = "CRED_HEARTBEAT";          // heartbeat_t
inline constexpr char kRound[] = "CRED_ROUND";                  // round_t
inline constexpr char kSessionEnd[] = "CRED_SESSION_END";       // session_end_t
inline constexpr char kAck[] = "CRED_ACK";                      // ack_t
inline constexpr char kHistory[] = "CRED_HISTORY";              // history_t

// Every channel above, e.g. for the recorder and monitoring tools.
inline constexpr std::array<const char*, 11> kAll = {
    kSessionStart, kBelief,     kPlanRequest, kPlanResult, kQuery, kPreference,
    kHeartbeat,    kRound,      kSessionEnd,  kAck,        kHistory};

}  // namespace cred::channels
