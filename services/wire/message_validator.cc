#include "services/wire/message_validator.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "common/check.h"
#include "services/wire/channels.h"
#include "services/wire/transport_pool.h"

namespace cred {

namespace {

// Collects the first failed check; later checks are skipped.
class Reason {
 public:
  bool ok() const { return text_.empty(); }
  const std::string& text() const { return text_; }

  template <class... Parts>
  Reason& Require(bool condition, const Parts&... parts) {
    if (ok() && !condition) {
      std::ostringstream os;
      (os << ... << parts);
      text_ = os.str();
    }
    return *this;
  }

  Reason& Merge(const std::string& prefix, const std::string& reason) {
    if (ok() && !reason.empty()) text_ = prefix + reason;
    return *this;
  }

 private:
  std::string text_;
};

template <class Vector>
bool AllFinite(const Vector& v) {
  for (const auto& x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

template <class Matrix>
bool AllFiniteRows(const Matrix& m) {
  for (const auto& row : m) {
    if (!AllFinite(row)) return false;
  }
  return true;
}

bool FiniteNonNegative(double x) { return std::isfinite(x) && x >= 0; }

}  // namespace

MessageValidator::MessageValidator(Options options) : options_(std::move(options)) {
  CRED_CHECK_ARG(options_.feature_dim >= 0, "negative feature_dim " << options_.feature_dim);
  CRED_CHECK_ARG(options_.theta_dim >= 0, "negative theta_dim " << options_.theta_dim);
  CRED_CHECK_ARG(options_.min_round >= 0, "negative min_round " << options_.min_round);
}

void MessageValidator::set_session_id(const std::string& session_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  options_.session_id = session_id;
}

void MessageValidator::set_feature_dim(int feature_dim) {
  CRED_CHECK_ARG(feature_dim >= 0, "negative feature_dim " << feature_dim);
  std::lock_guard<std::mutex> lock(mutex_);
  options_.feature_dim = feature_dim;
}

void MessageValidator::set_theta_dim(int theta_dim) {
  CRED_CHECK_ARG(theta_dim >= 0, "negative theta_dim " << theta_dim);
  std::lock_guard<std::mutex> lock(mutex_);
  options_.theta_dim = theta_dim;
}

void MessageValidator::set_min_round(int round) {
  CRED_CHECK_ARG(round >= 0, "negative round " << round);
  std::lock_guard<std::mutex> lock(mutex_);
  options_.min_round = round;
}

int MessageValidator::min_round() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return options_.min_round;
}

std::string MessageValidator::session_id() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return options_.session_id;
}

MessageValidator::Options MessageValidator::options() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return options_;
}

void MessageValidator::LogRejection(const std::string& channel, const std::string& sender,
                                    const std::string& reason) {
  rejected_.fetch_add(1);
  spdlog::warn("rejected {} from {}: {}", channel, sender.empty() ? "<no sender>" : sender,
               reason);
}

// ------------------------------------------------------------------- helpers
// Shared parts of the checks, as free functions of the snapshot.

namespace {

using Context = MessageValidator::Options;

// subject_to_round: false for session-level messages.
void CheckHeader(const header_t& h, const Context& c, bool subject_to_round, Reason& r) {
  r.Require(!h.sender.empty(), "header: empty sender")
      .Require(h.sender.size() <= 256, "header: sender longer than 256 bytes")
      .Require(!h.session_id.empty(), "header: empty session id")
      .Require(h.session_id.size() <= 256, "header: session id longer than 256 bytes")
      .Require(c.session_id.empty() || h.session_id == c.session_id, "session '", h.session_id,
               "' is not ours ('", c.session_id, "')")
      .Require(h.round >= 0, "header: negative round ", h.round)
      .Require(h.seq >= 0, "header: negative seq ", h.seq)
      .Require(h.utime >= 0, "header: negative utime ", h.utime);
  if (subject_to_round) {
    r.Require(h.round >= c.min_round, "stale round ", h.round, " (current round ", c.min_round,
              ")");
  }
}

void CheckFeatureDim(int dim, const char* what, const Context& c, Reason& r) {
  r.Require(dim >= 1 && dim <= c.limits.max_feature_dim, what, ": dimension ", dim,
            " outside [1, ", c.limits.max_feature_dim, "]")
      .Require(c.feature_dim == 0 || dim == c.feature_dim, what, ": dimension ", dim,
               ", the session's is ", c.feature_dim);
}

void CheckTheta(int dim, const std::vector<double>& theta, const Context& c, Reason& r) {
  r.Require(dim >= 0 && dim <= c.limits.max_theta_dim, "theta: dimension ", dim, " outside [0, ",
            c.limits.max_theta_dim, "]")
      .Require(c.theta_dim == 0 || dim == c.theta_dim, "theta: dimension ", dim,
               ", the session's is ", c.theta_dim)
      .Require(AllFinite(theta), "theta: NaN or infinite entry");
}

void CheckText(const std::string& text, const char* what, const Context& c, Reason& r) {
  r.Require(text.size() <= c.limits.max_text_bytes, what, ": ", text.size(), " bytes, limit ",
            c.limits.max_text_bytes);
}

// Where plan traffic may be sent (docs/pipeline.md, "Plan traffic").
void CheckPlanUrl(const std::string& url, const char* what, Reason& r) {
  r.Require(IsPlanUrl(url), what, ": '", url.substr(0, 64),
            "' is neither empty nor a udpm:// URL of at most 256 bytes");
}

std::string CheckTrajectory(const trajectory_t& t, const Context& c) {
  Reason r;
  r.Merge("", CheckShape(t));
  CheckFeatureDim(t.num_features, "features", c, r);
  r.Require(AllFinite(t.features), "features: NaN or infinite entry")
      .Require(t.num_points <= c.limits.max_points, "path: ", t.num_points, " points, limit ",
               c.limits.max_points)
      .Require(t.num_states <= c.limits.max_points, "states: ", t.num_states, " states, limit ",
               c.limits.max_points)
      .Require(AllFinite(t.x) && AllFinite(t.y), "path: NaN or infinite point");
  CheckText(t.note, "note", c, r);
  return r.text();
}

}  // namespace

// -------------------------------------------------------------------- checks

// Each check works on a snapshot of the expectations, so a concurrent
// set_min_round cannot tear it.

std::string MessageValidator::Check(const session_start_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, false, r);
  r.Require(!m.domain.empty(), "empty domain")
      .Require(!m.method.empty(), "empty method")
      .Require(m.num_rounds >= 1, "num_rounds ", m.num_rounds, " < 1")
      .Require(m.num_answers >= 0 && m.num_answers <= m.num_rounds, "num_answers ",
               m.num_answers, " outside [0, num_rounds]");
  CheckText(m.fingerprint, "fingerprint", c, r);
  CheckFeatureDim(m.num_features, "features", c, r);
  std::set<std::string> names(m.feature_names.begin(), m.feature_names.end());
  r.Require(names.size() == m.feature_names.size(), "feature names are not unique")
      .Require(!names.count(""), "empty feature name")
      .Require(std::all_of(m.feature_units.begin(), m.feature_units.end(),
                           [](const std::string& u) { return u.size() <= 32; }),
               "a feature unit longer than 32 characters")
      .Require(m.theta_dim >= 0 && m.theta_dim <= c.limits.max_theta_dim, "theta_dim ",
               m.theta_dim, " outside [0, ", c.limits.max_theta_dim, "]")
      .Require(c.theta_dim == 0 || m.theta_dim == c.theta_dim, "theta_dim ", m.theta_dim,
               ", expected ", c.theta_dim)
      .Require(AllFinite(m.true_w), "true_w: NaN or infinite entry");
  if (m.has_true_w) {
    double norm2 = 0;
    for (double w : m.true_w) norm2 += w * w;
    r.Require(norm2 > 0, "has_true_w but true_w is zero");
  }
  CheckText(m.config_json, "config_json", c, r);
  r.Require(!r.ok() || nlohmann::json::accept(m.config_json), "config_json is not valid JSON");
  return r.text();
}

std::string MessageValidator::Check(const belief_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, true, r);
  r.Require(m.num_samples >= 1 && m.num_samples <= c.limits.max_samples, "num_samples ",
            m.num_samples, " outside [1, ", c.limits.max_samples, "]");
  CheckFeatureDim(m.dim, "samples", c, r);
  r.Require(AllFiniteRows(m.samples), "samples: NaN or infinite entry")
      .Require(AllFinite(m.mean), "mean: NaN or infinite entry");
  if (r.ok()) {
    // The prior is uniform on the unit ball; float32 rounding allows a hair.
    for (size_t i = 0; i < m.samples.size() && r.ok(); ++i) {
      double norm2 = 0;
      for (float w : m.samples[i]) norm2 += static_cast<double>(w) * w;
      r.Require(norm2 <= 1.0 + 1e-4, "sample ", i, " lies outside the unit ball (|w| = ",
                std::sqrt(norm2), ")");
    }
  }
  r.Require(std::isfinite(m.acceptance_rate) && m.acceptance_rate >= 0 && m.acceptance_rate <= 1,
            "acceptance_rate ", m.acceptance_rate, " outside [0, 1]")
      .Require(FiniteNonNegative(m.effective_sample_size), "effective_sample_size ",
               m.effective_sample_size, " is not a finite non-negative number")
      .Require(m.num_answers >= 0, "negative num_answers ", m.num_answers)
      .Require(FiniteNonNegative(m.sampling_ms), "sampling_ms ", m.sampling_ms,
               " is not a finite non-negative number");
  return r.text();
}

std::string MessageValidator::Check(const plan_request_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, true, r);
  r.Require(m.request_id >= 0, "negative request_id ", m.request_id)
      .Require(!m.worker_id.empty(), "empty worker_id")
      .Require(!m.domain.empty(), "empty domain");
  CheckPlanUrl(m.reply_url, "reply_url", r);
  CheckTheta(m.theta_dim, m.theta, c, r);
  switch (m.kind) {
    case plan_request_t::KIND_OPTIMAL:
    case plan_request_t::KIND_EPSILON_GREEDY:
      r.Require(m.num_weights >= 1 && m.num_weights <= c.limits.max_weights, "num_weights ",
                m.num_weights, " outside [1, ", c.limits.max_weights, "]");
      CheckFeatureDim(m.dim, "weights", c, r);
      r.Require(AllFiniteRows(m.weights), "weights: NaN or infinite entry");
      if (m.kind == plan_request_t::KIND_EPSILON_GREEDY) {
        r.Require(std::isfinite(m.epsilon) && m.epsilon >= 0 && m.epsilon <= 1, "epsilon ",
                  m.epsilon, " outside [0, 1]");
      }
      break;
    case plan_request_t::KIND_RANDOM_ROLLOUTS:
      r.Require(m.count >= 1 && m.count <= c.limits.max_rollouts, "count ", m.count,
                " outside [1, ", c.limits.max_rollouts, "]");
      break;
    default:
      r.Require(false, "unknown kind ", static_cast<int>(m.kind));
  }
  return r.text();
}

std::string MessageValidator::Check(const plan_result_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, true, r);
  r.Require(m.request_id >= 0, "negative request_id ", m.request_id)
      .Require(!m.worker_id.empty(), "empty worker_id")
      .Require(FiniteNonNegative(m.plan_ms), "plan_ms ", m.plan_ms,
               " is not a finite non-negative number")
      .Require(FiniteNonNegative(m.queue_ms), "queue_ms ", m.queue_ms,
               " is not a finite non-negative number");
  CheckText(m.error, "error", c, r);
  if (m.error.empty()) {
    r.Require(m.num_trajectories >= 1 && m.num_trajectories <= c.limits.max_trajectories,
              "num_trajectories ", m.num_trajectories, " outside [1, ", c.limits.max_trajectories,
              "]");
  } else {
    r.Require(m.num_trajectories == 0, "a failed result carries trajectories");
  }
  for (size_t i = 0; i < m.trajectories.size() && r.ok(); ++i) {
    r.Merge("trajectories[" + std::to_string(i) + "] ", CheckTrajectory(m.trajectories[i], c));
  }
  return r.text();
}

std::string MessageValidator::Check(const query_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, true, r);
  r.Require(!m.method.empty(), "empty method");
  CheckTheta(m.theta_dim, m.theta, c, r);
  r.Merge("trajectory A ", CheckTrajectory(m.a, c))
      .Merge("trajectory B ", CheckTrajectory(m.b, c))
      .Require(m.a.num_features == m.b.num_features, "trajectories A and B have ",
               m.a.num_features, " and ", m.b.num_features, " features")
      .Require(std::isfinite(m.info_gain), "info_gain is ", m.info_gain)
      .Require(m.environments_evaluated >= 0, "negative environments_evaluated")
      .Require(FiniteNonNegative(m.generation_ms), "generation_ms ", m.generation_ms,
               " is not a finite non-negative number");
  return r.text();
}

std::string MessageValidator::Check(const preference_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, true, r);
  r.Require(m.answer == preference_t::PREFER_A || m.answer == preference_t::PREFER_B ||
                m.answer == preference_t::WITHDRAWN,
            "answer ", static_cast<int>(m.answer), " is neither +1 (A), -1 (B) nor 0 (withdrawn)")
      .Require(m.reason.size() <= 1024, "reason of ", m.reason.size(), " bytes (at most 1024)")
      .Require(!m.source.empty(), "empty source")
      .Require(FiniteNonNegative(m.response_ms), "response_ms ", m.response_ms,
               " is not a finite non-negative number");
  return r.text();
}

std::string MessageValidator::Check(const heartbeat_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  r.Require(!m.header.sender.empty(), "header: empty sender")
      .Require(m.header.seq >= 0, "header: negative seq ", m.header.seq)
      .Require(!m.role.empty(), "empty role")
      .Require(m.role != kPlannerWorkerRole || !m.worker_id.empty(),
               "a planner worker's heartbeat without worker_id")
      .Require(m.role != kPlannerWorkerRole || !m.domain.empty(),
               "a planner worker's heartbeat without domain")
      .Require(m.state >= heartbeat_t::STATE_IDLE && m.state <= heartbeat_t::STATE_STOPPING,
               "unknown state ", static_cast<int>(m.state))
      .Require(m.requests_handled >= 0, "negative requests_handled")
      .Require(m.num_pending <= 4096, "num_pending ", m.num_pending, " above 4096");
  for (const std::string* text : {&m.role, &m.worker_id, &m.domain, &m.fingerprint}) {
    r.Require(text->size() <= 256, "heartbeat text field longer than 256 bytes");
  }
  CheckPlanUrl(m.plan_url, "plan_url", r);
  return r.text();
}

std::string MessageValidator::Check(const round_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, true, r);
  r.Require(!m.method.empty(), "empty method");
  CheckTheta(m.theta_dim, m.theta, c, r);
  CheckFeatureDim(m.num_features, "features", c, r);
  r.Require(AllFinite(m.features_a) && AllFinite(m.features_b),
            "features: NaN or infinite entry")
      .Require(AllFinite(m.belief_mean), "belief_mean: NaN or infinite entry")
      .Require(std::isfinite(m.info_gain), "info_gain is ", m.info_gain)
      .Require(m.answer == 1 || m.answer == -1, "answer ", static_cast<int>(m.answer),
               " is neither +1 (A) nor -1 (B)")
      .Require(!m.has_accuracy || (std::isfinite(m.accuracy) && std::abs(m.accuracy) <= 1 + 1e-9),
               "accuracy ", m.accuracy, " outside [-1, 1]")
      .Require(!m.has_accuracy || (std::isfinite(m.trajectory_accuracy) &&
                                   std::abs(m.trajectory_accuracy) <= 1 + 1e-9),
               "trajectory_accuracy ", m.trajectory_accuracy, " outside [-1, 1]")
      .Require(m.distinct_candidates >= 0, "negative distinct_candidates")
      .Require(FiniteNonNegative(m.wall_ms), "wall_ms ", m.wall_ms,
               " is not a finite non-negative number")
      .Require(FiniteNonNegative(m.generation_ms), "generation_ms ", m.generation_ms,
               " is not a finite non-negative number")
      .Require(m.environments_evaluated >= 0, "negative environments_evaluated")
      .Require(FiniteNonNegative(m.response_ms), "response_ms ", m.response_ms,
               " is not a finite non-negative number")
      .Require(m.answer_source.size() <= 64, "answer_source of ", m.answer_source.size(),
               " bytes (at most 64)");
  return r.text();
}

std::string MessageValidator::Check(const session_end_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, false, r);
  r.Require(m.why == session_end_t::WHY_COMPLETED || m.why == session_end_t::WHY_ABORTED ||
                m.why == session_end_t::WHY_INTERRUPTED,
            "unknown why ", static_cast<int>(m.why))
      .Require(m.rounds_completed >= 0, "negative rounds_completed");
  CheckText(m.detail, "detail", c, r);
  return r.text();
}

std::string MessageValidator::Check(const ack_t& m) const {
  const Context c = options();
  Reason r;
  CheckHeader(m.header, c, false, r);
  r.Require(m.channel == channels::kSessionStart || m.channel == channels::kRound ||
                m.channel == channels::kSessionEnd,
            "acknowledges unknown channel '", m.channel.substr(0, 64), "'")
      .Require(m.status == ack_t::STORED || m.status == ack_t::CONFLICT ||
                   m.status == ack_t::REFUSED,
               "unknown status ", static_cast<int>(m.status));
  CheckText(m.detail, "detail", c, r);
  return r.text();
}

std::string MessageValidator::Check(const history_t& m) const {
  const Context c = options();
  Reason r;
  r.Merge("", CheckShape(m));
  CheckHeader(m.header, c, false, r);
  r.Require(m.first_round >= 1, "first_round ", m.first_round, " < 1")
      .Require(m.num_rounds >= 1, "num_rounds ", m.num_rounds, " < 1");
  CheckFeatureDim(m.num_features, "features", c, r);
  for (size_t i = 0; i < m.answers.size() && r.ok(); ++i) {
    r.Require(m.answers[i] == 1 || m.answers[i] == -1, "answers[", i, "] is ",
              static_cast<int>(m.answers[i]), ", neither +1 nor -1");
  }
  r.Require(AllFiniteRows(m.features_a) && AllFiniteRows(m.features_b),
            "features: NaN or infinite entry");
  return r.text();
}

}  // namespace cred
