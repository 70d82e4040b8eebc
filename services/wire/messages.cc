#include "services/wire/messages.h"

#include <cctype>
#include <chrono>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/check.h"
#include "lcmtypes/cred_wire_layouts.h"

namespace cred {

namespace {

// "" when count >= 0 and size == count, else the mismatch.
template <class Array>
std::string CountMismatch(const char* name, int64_t count, const Array& array) {
  if (count < 0) return std::string(name) + ": negative count " + std::to_string(count);
  if (static_cast<int64_t>(array.size()) != count) {
    return std::string(name) + ": count " + std::to_string(count) + " but " +
           std::to_string(array.size()) + " elements";
  }
  return "";
}

template <class Rows>
std::string MatrixMismatch(const char* name, int64_t rows, int64_t cols, const Rows& matrix) {
  std::string error = CountMismatch(name, rows, matrix);
  if (!error.empty()) return error;
  if (cols < 0) return std::string(name) + ": negative column count " + std::to_string(cols);
  for (size_t i = 0; i < matrix.size(); ++i) {
    if (static_cast<int64_t>(matrix[i].size()) != cols) {
      return std::string(name) + ": row " + std::to_string(i) + " has " +
             std::to_string(matrix[i].size()) + " elements, expected " + std::to_string(cols);
    }
  }
  return "";
}

// The first non-empty reason, or "".
std::string FirstError(std::initializer_list<std::string> errors) {
  for (const std::string& error : errors) {
    if (!error.empty()) return error;
  }
  return "";
}

std::string Prefixed(const std::string& prefix, const std::string& error) {
  return error.empty() ? error : prefix + error;
}

// Each type's fields in wire order, from the .lcm files (lcmtypes/CMakeLists.txt).
const char* LayoutOf(const std::string& type_name) {
  static const std::map<std::string, const char*> kLayouts = [] {
    std::map<std::string, const char*> layouts;
    for (const auto& [name, layout] : kWireLayouts) layouts[name] = layout;
    return layouts;
  }();
  const auto it = kLayouts.find(type_name);
  return it == kLayouts.end() ? nullptr : it->second;
}

constexpr char kTruncated[] = "truncated or inconsistent lengths";

// Walks `layout` from *pos as lcm-gen's decoder reads it; "" or why it cannot.
std::string WalkLayout(const std::string& layout, const uint8_t* data, size_t size, size_t* pos) {
  std::map<std::string, int64_t> values;  // the fields marked =name
  const auto take = [&](size_t n) {
    if (size - *pos < n) return false;
    *pos += n;
    return true;
  };
  const auto big_endian = [&](int bytes) {
    uint32_t v = 0;
    for (int i = bytes; i > 0; --i) v = (v << 8) | data[*pos - static_cast<size_t>(i)];
    return bytes == 2 ? int64_t{static_cast<int16_t>(v)} : int64_t{static_cast<int32_t>(v)};
  };
  std::istringstream fields(layout);
  for (std::string field; fields >> field;) {
    // The dimensions; the decoder sizes the columns only when there is a row.
    int64_t repeat = 1;
    for (size_t star; (star = field.find('*')) != std::string::npos; field.erase(0, star + 1)) {
      const std::string dim = field.substr(0, star);
      const int64_t count =
          std::isdigit(static_cast<unsigned char>(dim[0])) ? std::stoll(dim) : values.at(dim);
      if (repeat > 0 && count < 0) return "array count " + std::to_string(count) + " out of range";
      repeat *= count;
    }
    const size_t equals = field.find('=');
    const std::string kind = field.substr(0, equals);
    if (kind == "1" || kind == "2" || kind == "4" || kind == "8") {
      const int bytes = kind[0] - '0';
      if (!take(static_cast<size_t>(repeat) * static_cast<size_t>(bytes))) return kTruncated;
      if (equals != std::string::npos) values[field.substr(equals + 1)] = big_endian(bytes);
    } else if (kind == "s") {
      for (int64_t i = 0; i < repeat; ++i) {
        if (!take(4)) return kTruncated;
        const int64_t length = big_endian(4);
        if (length < 1) return "string length " + std::to_string(length) + " out of range";
        if (!take(static_cast<size_t>(length))) return kTruncated;
      }
    } else {
      const char* nested = LayoutOf(kind);
      if (nested == nullptr) throw std::logic_error("no wire layout for " + kind);
      for (int64_t i = 0; i < repeat; ++i) {
        std::string error = WalkLayout(nested, data, size, pos);
        if (!error.empty()) return error;
      }
    }
  }
  return "";
}

}  // namespace

std::string CheckEncoding(const std::string& type_name, const uint8_t* data, size_t size) {
  const char* layout = LayoutOf(type_name);
  if (layout == nullptr) throw std::logic_error("no wire layout for " + type_name);
  size_t pos = 0;
  return WalkLayout(layout, data, size, &pos);
}

int64_t NowUtime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int64_t ProcessInstance() {
  static const int64_t instance = [] {
    std::random_device device;
    std::seed_seq seq{device(), device(), static_cast<unsigned>(NowUtime()),
                      static_cast<unsigned>(NowUtime() >> 32)};
    std::mt19937_64 engine(seq);
    return static_cast<int64_t>(engine() >> 1);  // non-negative
  }();
  return instance;
}

HeaderStamper::HeaderStamper(std::string sender)
    : sender_(std::move(sender)), instance_(ProcessInstance()) {
  CRED_CHECK_ARG(!sender_.empty(), "a header's sender must not be empty");
}

header_t HeaderStamper::Make(const std::string& session_id, int32_t round) {
  header_t header{};
  header.session_id = session_id;
  header.round = round;
  header.seq = next_seq_.fetch_add(1);
  header.utime = NowUtime();
  header.sender = sender_;
  header.instance = instance_;
  return header;
}

std::string CheckShape(const header_t&) { return ""; }

std::string CheckShape(const session_start_t& m) {
  return FirstError({CountMismatch("feature_names", m.num_features, m.feature_names),
                     CountMismatch("feature_units", m.num_features, m.feature_units),
                     CountMismatch("true_w", m.num_features, m.true_w),
                     m.theta_dim < 0 ? "theta_dim: negative" : ""});
}

std::string CheckShape(const belief_t& m) {
  return FirstError({MatrixMismatch("samples", m.num_samples, m.dim, m.samples),
                     CountMismatch("mean", m.dim, m.mean)});
}

std::string CheckShape(const plan_request_t& m) {
  return FirstError({CountMismatch("theta", m.theta_dim, m.theta),
                     MatrixMismatch("weights", m.num_weights, m.dim, m.weights)});
}

std::string CheckShape(const trajectory_t& m) {
  return FirstError({CountMismatch("features", m.num_features, m.features),
                     CountMismatch("x", m.num_points, m.x), CountMismatch("y", m.num_points, m.y),
                     CountMismatch("states", m.num_states, m.states)});
}

std::string CheckShape(const plan_result_t& m) {
  std::string error = CountMismatch("trajectories", m.num_trajectories, m.trajectories);
  for (size_t i = 0; error.empty() && i < m.trajectories.size(); ++i) {
    error = Prefixed("trajectories[" + std::to_string(i) + "].", CheckShape(m.trajectories[i]));
  }
  return error;
}

std::string CheckShape(const query_t& m) {
  return FirstError({CountMismatch("theta", m.theta_dim, m.theta), Prefixed("a.", CheckShape(m.a)),
                     Prefixed("b.", CheckShape(m.b))});
}

std::string CheckShape(const preference_t&) { return ""; }
std::string CheckShape(const heartbeat_t& m) {
  return CountMismatch("pending", m.num_pending, m.pending);
}

std::string CheckShape(const round_t& m) {
  return FirstError({CountMismatch("theta", m.theta_dim, m.theta),
                     CountMismatch("features_a", m.num_features, m.features_a),
                     CountMismatch("features_b", m.num_features, m.features_b),
                     CountMismatch("belief_mean", m.num_features, m.belief_mean)});
}

std::string CheckShape(const session_end_t&) { return ""; }
std::string CheckShape(const ack_t&) { return ""; }

std::string CheckShape(const history_t& m) {
  return FirstError({CountMismatch("answers", m.num_rounds, m.answers),
                     MatrixMismatch("features_a", m.num_rounds, m.num_features, m.features_a),
                     MatrixMismatch("features_b", m.num_rounds, m.num_features, m.features_b)});
}

int16_t MessageCount(size_t n, const char* what) {
  CRED_CHECK_ARG(n <= static_cast<size_t>(kMaxMessageCount),
                 what << ": " << n << " elements, a message carries at most " << kMaxMessageCount);
  return static_cast<int16_t>(n);
}

std::vector<double> ToStdVector(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

Eigen::VectorXd ToEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

trajectory_t ToMessage(const Trajectory& t) {
  trajectory_t m{};
  m.num_features = MessageCount(static_cast<size_t>(t.features.size()), "trajectory features");
  m.features = ToStdVector(t.features);
  m.num_points = MessageCount(t.path.size(), "trajectory path");
  m.x.reserve(t.path.size());
  m.y.reserve(t.path.size());
  for (const Eigen::Vector2d& p : t.path) {
    m.x.push_back(static_cast<float>(p.x()));
    m.y.push_back(static_cast<float>(p.y()));
  }
  m.num_states = MessageCount(t.states.size(), "trajectory states");
  m.states = t.states;
  m.reached_goal = t.reached_goal;
  m.note = t.note;
  return m;
}

Trajectory FromMessage(const trajectory_t& m) {
  const std::string shape = CheckShape(m);
  CRED_CHECK_ARG(shape.empty(), "inconsistent trajectory_t: " << shape);
  Trajectory t;
  t.features = ToEigen(m.features);
  t.path.reserve(m.x.size());
  for (size_t i = 0; i < m.x.size(); ++i) t.path.emplace_back(m.x[i], m.y[i]);
  t.states = m.states;
  t.reached_goal = m.reached_goal;
  t.note = m.note;
  return t;
}

}  // namespace cred
