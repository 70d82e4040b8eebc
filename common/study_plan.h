#pragma once
// A user study's plan, as a JSON file (docs/study.md; the paper's design is
// deploy/studies/cred-paper.json): the tasks (a domain, the instructions a
// participant reads and the weights they instruct), the conditions (query
// methods, hidden from participants), the queries per condition, the
// questionnaires after each condition, and how the order of the conditions is
// counterbalanced over participants. It only describes the study; running it
// is the study runner's part.
//
// Counterbalancing:
// * "latin-square": Williams' balanced Latin square over the conditions
//   (each condition follows every other equally often; for an odd number of
//   conditions the square and its mirror, 2k orders). Participant p meets task
//   t's conditions in order (p + t) mod (number of orders), so consecutive
//   participants, and one participant's tasks, get different orders.
// * "random": a uniformly random order per participant and task, from the
//   plan's seed (a Fisher-Yates shuffle on SplitMix64 streams: the same on
//   every platform).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/method.h"

namespace cred {

struct StudyTask {
  std::string name;          // e.g. "tabletop"; unique in the plan
  nlohmann::json domain;     // the domain config (domains/registry.h), e.g. {"name": "tabletop"}
  std::string instructions;  // what the participant is told to prefer
  // The instructed reward, by feature name (the ground truth of the
  // reward correlation); need not be unit length.
  std::vector<std::pair<std::string, double>> instructed_w;
};

struct StudyCondition {
  std::string name;  // e.g. "CRED"; never shown to a participant
  Method method = Method::kCred;
};

struct StudyQuestionnaire {
  enum class Kind {
    kNasaTlx,  // the six NASA-TLX scales; raw TLX is their mean
    kLikert,   // one statement rated 1..points
  };
  std::string id;  // unique in the plan, e.g. "tlx", "ease"
  Kind kind = Kind::kLikert;
  std::string text;  // the Likert statement ("" for NASA-TLX)
  int points = 7;    // the scale's points, 1..points
  std::string low_label = "strongly disagree";
  std::string high_label = "strongly agree";
};

// One step of a participant's way through a study, in order: consent, then
// per task its instructions and, per condition in the participant's order,
// the condition's session (its queries) and the questionnaires; the end.
struct StudyStepPlan {
  enum class Kind { kConsent, kInstructions, kSession, kQuestionnaire, kEnd };
  Kind kind = Kind::kConsent;
  int task = -1;       // index into StudyPlan::tasks (instructions, session, questionnaire)
  int condition = -1;  // index into StudyPlan::conditions (session, questionnaire)
};
// "consent", "instructions", "session", "questionnaire", "end".
std::string StudyStepKindName(StudyStepPlan::Kind kind);
// The inverse; InvalidArgument for another name.
StudyStepPlan::Kind StudyStepKindFromName(const std::string& name);

// The six NASA-TLX scales, in the order they are asked.
const std::vector<std::string>& NasaTlxScales();

struct StudyPlan {
  enum class Counterbalancing { kLatinSquare, kRandom };

  std::string name;
  int participants = 0;           // planned
  uint64_t seed = 0;              // sessions and random orders derive from it
  // What a participant reads and agrees to before the first task.
  std::string consent =
      "You are taking part in a study of how a robot learns what a person prefers. You will "
      "be shown pairs of robot trajectories and asked which you prefer, and after each part "
      "you will answer a few questions about it. Your answers are stored without your name. "
      "You may stop at any time.";
  int queries_per_condition = 6;  // the rounds of each condition's session
  // Environments θ each query evaluates, the budget of every method
  // (QueryGenerator::Options::environment_evaluations); the paper's 30 unless
  // the plan says otherwise (a pilot or a test may ask for fewer, so that a
  // query is ready sooner).
  int environment_evaluations = 30;
  // Bayesian optimisation's batch q and its random initial environments
  // (QueryGenerator::Options::bo_batch, BayesianOptimization init_points) for
  // every session of the study; 0, the default, leaves them to the runner,
  // which chooses them for its planner workers (BoBatchForWorkers,
  // BoInitPointsForWorkers), so that a study resumed on a host with another
  // number of cores may ask other queries. Both at most
  // environment_evaluations.
  int bo_batch = 0;
  int bo_init_points = 0;
  Counterbalancing counterbalancing = Counterbalancing::kLatinSquare;
  std::vector<StudyTask> tasks;              // done in this order
  std::vector<StudyCondition> conditions;    // counterbalanced within each task
  std::vector<StudyQuestionnaire> questionnaires;  // after each condition, in this order

  // Throws InvalidArgument naming the key for a missing, mistyped or
  // out-of-range value, duplicate names or ids, or an unknown method.
  static StudyPlan FromJson(const nlohmann::json& json);
  // Reads and parses a plan file; InvalidArgument names the file.
  static StudyPlan Load(const std::string& path);
  nlohmann::json ToJson() const;

  // The order (indexes into conditions) in which participant p (0-based)
  // meets the conditions of task t.
  std::vector<int> ConditionOrder(int participant, int task) const;

  // Participant p's steps (see StudyStepPlan), their conditions in ConditionOrder(p, t).
  std::vector<StudyStepPlan> Steps(int participant) const;

  // The seed of participant p's sessions of task t: one per task, shared by
  // its conditions (as cred-experiment's methods share a user's seed), so
  // the conditions start from the same belief samples.
  uint64_t SessionSeed(int participant, int task) const;

  // Task t's instructed weights in the order of feature_names (the domain's),
  // scaled to unit length. Throws InvalidArgument when the names differ.
  Eigen::VectorXd InstructedWeights(int task, const std::vector<std::string>& feature_names) const;
};

// Williams' balanced Latin square of k conditions: k orders for an even k,
// 2k for an odd k; each a permutation of 0..k-1.
std::vector<std::vector<int>> BalancedLatinSquare(int k);

}  // namespace cred
