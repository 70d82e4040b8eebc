#pragma once
// Everything that defines a CRED session, as one struct that round-trips
// through JSON: the session_start_t message carries it, the session store
// keeps it, and every service of a multi-process session reads the same one.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "common/belief.h"
#include "common/query_generator.h"

namespace cred {

// Who answers the queries.
struct UserConfig {
  // Simulated, or a person: at a terminal, or at the web collector's page.
  enum class Kind { kSimulated, kTerminal, kWeb };
  Kind kind = Kind::kSimulated;
  // Simulated users: "default" (resolved to "user-study" where the domain
  // has one, else "kmeans:0"), "user-study" (the domain's user-study ground truth),
  // "kmeans:<i>" (the i-th of the 10 K-means ground truths, i in 0..9), or
  // "custom" (w given explicitly).
  std::string preset = "user-study";
  Eigen::VectorXd w;  // resolved, unit length; empty for a person
  double beta = 0.0;  // 0: noiseless; > 0: Boltzmann-rational with this β
  uint64_t seed = 0;  // Boltzmann draws
};

struct SessionConfig {
  std::string session_id;
  nlohmann::json domain;  // domains/registry.h schema
  int rounds = 20;
  uint64_t seed = 0;
  QueryGenerator::Options generator;  // generator.method is the session's method
  BeliefSampler::Options belief;      // belief.seed is derived per round from `seed`
  UserConfig user;

  nlohmann::json ToJson() const;
  // Throws InvalidArgument naming the key on a missing or mistyped value.
  static SessionConfig FromJson(const nlohmann::json& json);
  // Range checks (rounds ≥ 1, sizes, β); throws InvalidArgument.
  void Validate() const;
};

// The K-means ground-truth users' seed (DESIGN.md §4), shared by the tools so
// "kmeans:3" means the same user everywhere.
inline constexpr uint64_t kGroundTruthUsersSeed = 2024;

// The belief sampler's seed for the belief after `num_answers` answers: the
// pipeline and the experiment tool derive it the same way, so a session is
// reproducible from its seed whichever runs it.
uint64_t BeliefSeed(uint64_t session_seed, int num_answers);

// Resolves config.user.w for a simulated user from its preset on `domain`
// ("user-study", "kmeans:<i>"; "custom" keeps w, normalised). Throws
// InvalidArgument on an unknown preset or a w of the wrong dimension.
class Domain;
void ResolveUserWeights(const Domain& domain, UserConfig* user);

}  // namespace cred
