#include "services/wire/round_messages.h"

#include "services/wire/channels.h"

#include "common/check.h"

namespace cred {

belief_t ToMessage(const Belief& belief, header_t header) {
  belief_t m;
  m.header = std::move(header);
  m.num_samples = MessageCount(belief.samples.rows(), "belief samples");
  m.dim = MessageCount(belief.samples.cols(), "belief dimension");
  m.samples.assign(m.num_samples, std::vector<float>(m.dim));
  for (int s = 0; s < m.num_samples; ++s) {
    for (int j = 0; j < m.dim; ++j) m.samples[s][j] = static_cast<float>(belief.samples(s, j));
  }
  m.mean = ToStdVector(belief.mean);
  m.acceptance_rate = belief.acceptance_rate;
  m.effective_sample_size = belief.effective_sample_size;
  m.num_answers = belief.num_answers;
  m.sampling_ms = 0.0;
  return m;
}

Belief FromMessage(const belief_t& m, int expected_dim) {
  const std::string shape = CheckShape(m);
  CRED_CHECK_ARG(shape.empty(), shape);
  CRED_CHECK_ARG(m.num_samples >= 1, "belief has no samples");
  CRED_CHECK_ARG(expected_dim < 0 || m.dim == expected_dim,
                 "belief has dimension " << m.dim << ", the session has " << expected_dim);
  CRED_CHECK_ARG(m.num_answers >= 0, "belief has negative num_answers " << m.num_answers);
  Belief b;
  b.samples.resize(m.num_samples, m.dim);
  for (int s = 0; s < m.num_samples; ++s) {
    for (int j = 0; j < m.dim; ++j) b.samples(s, j) = m.samples[s][j];
  }
  b.mean = ToEigen(m.mean);
  CRED_CHECK_ARG(b.samples.allFinite() && b.mean.allFinite(), "belief contains NaN or Inf");
  b.acceptance_rate = m.acceptance_rate;
  b.effective_sample_size = m.effective_sample_size;
  b.num_answers = m.num_answers;
  return b;
}

plan_request_t ToMessage(const PlanJob& job, header_t header, int64_t request_id,
                         const std::string& worker_id, const std::string& domain) {
  plan_request_t m;
  m.header = std::move(header);
  m.request_id = request_id;
  m.worker_id = worker_id;
  m.domain = domain;
  m.kind = static_cast<int8_t>(job.kind);
  m.theta_dim = MessageCount(job.theta.size(), "theta");
  m.theta = ToStdVector(job.theta);
  m.num_weights = MessageCount(job.weights.rows(), "weights");
  m.dim = MessageCount(job.weights.cols(), "weight dimension");
  m.weights.assign(m.num_weights, std::vector<double>(m.dim));
  for (int i = 0; i < m.num_weights; ++i) {
    for (int j = 0; j < m.dim; ++j) m.weights[i][j] = job.weights(i, j);
  }
  m.count = job.count;
  m.epsilon = job.epsilon;
  m.rollout_seed = static_cast<int64_t>(job.seed);
  return m;
}

PlanJob FromMessage(const plan_request_t& m) {
  const std::string shape = CheckShape(m);
  CRED_CHECK_ARG(shape.empty(), shape);
  CRED_CHECK_ARG(m.kind >= 0 && m.kind <= 2, "unknown plan request kind " << int{m.kind});
  PlanJob job;
  job.kind = static_cast<PlanJob::Kind>(m.kind);
  job.theta = ToEigen(m.theta);
  job.weights.resize(m.num_weights, m.dim);
  for (int i = 0; i < m.num_weights; ++i) {
    for (int j = 0; j < m.dim; ++j) job.weights(i, j) = m.weights[i][j];
  }
  job.count = m.count;
  job.epsilon = m.epsilon;
  job.seed = static_cast<uint64_t>(m.rollout_seed);
  return job;
}

query_t ToMessage(const Query& query, header_t header) {
  query_t m;
  m.header = std::move(header);
  m.method = MethodName(query.method);
  m.theta_dim = MessageCount(query.theta.size(), "theta");
  m.theta = ToStdVector(query.theta);
  m.a = ToMessage(query.a);
  m.b = ToMessage(query.b);
  m.info_gain = query.info_gain;
  m.environments_evaluated = query.environments_evaluated;
  m.generation_ms = query.generation_ms;
  return m;
}

Query FromMessage(const query_t& m, int expected_features) {
  const std::string shape = CheckShape(m);
  CRED_CHECK_ARG(shape.empty(), shape);
  Query q;
  q.method = ParseMethod(m.method);
  q.theta = ToEigen(m.theta);
  q.a = FromMessage(m.a);
  q.b = FromMessage(m.b);
  CRED_CHECK_ARG(q.a.features.size() == expected_features &&
                     q.b.features.size() == expected_features,
                 "query trajectories have " << q.a.features.size() << " and "
                                            << q.b.features.size()
                                            << " features, the session has " << expected_features);
  CRED_CHECK_ARG(q.theta.allFinite() && q.a.features.allFinite() && q.b.features.allFinite() &&
                     std::isfinite(m.info_gain),
                 "query contains NaN or Inf");
  q.info_gain = m.info_gain;
  q.environments_evaluated = m.environments_evaluated;
  q.generation_ms = m.generation_ms;
  return q;
}

std::string CheckHeader(const header_t& header, const std::string& session_id, int min_round,
                        int max_round) {
  if (session_id.empty()) return "no session is active";
  if (header.session_id != session_id) {
    return "belongs to session '" + header.session_id + "', not '" + session_id + "'";
  }
  if (header.round < min_round || header.round > max_round) {
    return "round " + std::to_string(header.round) + " is not the expected " +
           (min_round == max_round ? std::to_string(min_round)
                                   : std::to_string(min_round) + ".." + std::to_string(max_round));
  }
  return "";
}

const char* SenderOf(const std::string& channel) {
  if (channel == channels::kBelief) return kBeliefSamplerSender;
  if (channel == channels::kPreference) return kCollectorSender;
  if (channel == channels::kAck) return kRecorderSender;
  if (channel == channels::kPlanResult || channel == channels::kHeartbeat) return nullptr;
  return kDesignerSender;
}

std::string CheckSender(const header_t& header, const std::string& channel) {
  const char* expected = SenderOf(channel);
  if (expected == nullptr || header.sender == expected) return "";
  return "sent by '" + header.sender.substr(0, 64) + "'; only '" + expected + "' may send it";
}

}  // namespace cred
