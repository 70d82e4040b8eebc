#pragma once
// Conversions between the core's structs (belief, plan job, query) and their
// LCM messages. FromMessage functions check shape, dimensions and finiteness
// and throw InvalidArgument saying what is wrong, so a handler can reject the
// message with that reason.

#include "common/belief.h"
#include "common/plan_job.h"
#include "common/query_generator.h"
#include "services/wire/messages.h"

namespace cred {

belief_t ToMessage(const Belief& belief, header_t header);
// expected_dim < 0: any dimension.
Belief FromMessage(const belief_t& message, int expected_dim);

plan_request_t ToMessage(const PlanJob& job, header_t header, int64_t request_id,
                         const std::string& worker_id, const std::string& domain);
PlanJob FromMessage(const plan_request_t& message);

query_t ToMessage(const Query& query, header_t header);
// Checks both trajectories have expected_features features.
Query FromMessage(const query_t& message, int expected_features);

// "" when header belongs to session_id (non-empty) and round is one of
// [min_round, max_round]; else the reason.
std::string CheckHeader(const header_t& header, const std::string& session_id, int min_round,
                        int max_round);

// The one sender that may publish on channel (docs/security.md); nullptr for
// the channels planner workers publish on under their own ids.
const char* SenderOf(const std::string& channel);
// "" when the header's sender may publish on channel (SenderOf), else why not.
std::string CheckSender(const header_t& header, const std::string& channel);

}  // namespace cred
