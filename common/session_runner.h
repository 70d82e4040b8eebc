#pragma once
// A whole session in one thread, without messages: the experiment tool's round
// loop. It makes exactly the decisions the pipeline makes for the same
// SessionConfig — belief sampler seeded by BeliefSeed, the designer's
// QueryGenerator, the preference collector's SimulatedUser, accuracy on the
// belief after the answer — and returns the RoundRecords the recorder would
// store, so an experiment's results file reads like a recorded session.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "common/accuracy.h"
#include "common/query_generator.h"
#include "common/session_config.h"
#include "common/session_store.h"
#include "common/users.h"
#include "common/domain.h"

namespace cred {

// The belief as the designer receives it in a BELIEF message: samples rounded
// to float32 (the message's type), mean and diagnostics in double. The query
// generator sees this, in the pipeline and here alike.
Belief AsTransmitted(const Belief& belief);

class SessionRunner {
 public:
  // `config` must describe a simulated user with resolved w (ResolveUserWeights)
  // on `domain`. Domain and backend must outlive the runner; the backend is
  // used from the calling thread only. Throws InvalidArgument on an invalid
  // config, a terminal user, or a w of the wrong dimension.
  SessionRunner(const Domain& domain, PlanningBackend& backend, SessionConfig config);

  // The sessions row the recorder writes on SESSION_START.
  SessionRecord Record(int64_t started_utime) const;

  // Runs rounds 1…config.rounds; on_round (if set) sees each completed round
  // before the next begins. Throws what the query generator throws.
  std::vector<RoundRecord> Run(const std::function<void(const RoundRecord&)>& on_round = {});

  const SessionConfig& config() const { return config_; }

 private:
  Belief SampleBelief(const std::vector<Preference>& answers) const;

  const Domain& domain_;
  PlanningBackend& backend_;
  SessionConfig config_;
  RewardAccuracy accuracy_;
  TrajectoryAccuracy trajectory_accuracy_;
};

}  // namespace cred
