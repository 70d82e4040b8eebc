#include "common/study_plan.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "common/check.h"
#include "common/json_integer.h"
#include "common/seed.h"

namespace cred {
namespace {

using nlohmann::json;

const char* CounterbalancingName(StudyPlan::Counterbalancing c) {
  return c == StudyPlan::Counterbalancing::kLatinSquare ? "latin-square" : "random";
}

const char* KindName(StudyQuestionnaire::Kind k) {
  return k == StudyQuestionnaire::Kind::kNasaTlx ? "nasa-tlx" : "likert";
}

// A uniform integer in [0, n) from a SplitMix64 stream, without the modulo
// bias (and without std::uniform_int_distribution, whose draws differ
// between standard libraries).
uint64_t UniformBelow(uint64_t n, uint64_t seed, uint64_t* counter) {
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  for (;;) {
    const uint64_t draw = DeriveSeed(seed, (*counter)++);
    if (draw < limit) return draw % n;
  }
}

}  // namespace

const std::vector<std::string>& NasaTlxScales() {
  static const std::vector<std::string> scales = {"mental demand", "physical demand",
                                                  "temporal demand", "performance",
                                                  "effort", "frustration"};
  return scales;
}

std::vector<std::vector<int>> BalancedLatinSquare(int k) {
  CRED_CHECK_ARG(k >= 1, "a Latin square needs at least one condition, got " << k);
  // First row 0, 1, k-1, 2, k-2, ...; the others add r to it (mod k).
  std::vector<int> first = {0};
  for (int step = 1; static_cast<int>(first.size()) < k; ++step) {
    first.push_back(step % 2 == 1 ? (step + 1) / 2 : k - step / 2);
  }
  std::vector<std::vector<int>> rows;
  for (int r = 0; r < k; ++r) {
    std::vector<int> row;
    for (const int c : first) row.push_back((c + r) % k);
    rows.push_back(row);
  }
  if (k % 2 == 1) {
    for (int r = 0; r < k; ++r) rows.push_back(std::vector<int>(rows[r].rbegin(), rows[r].rend()));
  }
  return rows;
}

StudyPlan StudyPlan::FromJson(const json& j) {
  StudyPlan plan;
  std::string where = "the plan";
  try {
    CRED_CHECK_ARG(j.is_object(), "a study plan is a JSON object");
    where = "name";
    plan.name = j.at("name").get<std::string>();
    where = "participants";
    plan.participants = GetInteger<int>(j.at("participants"), "participants");
    where = "seed";
    plan.seed = GetInteger<uint64_t>(j.at("seed"), "seed");
    where = "queries_per_condition";
    plan.queries_per_condition =
        GetInteger<int>(j.at("queries_per_condition"), "queries_per_condition");
    where = "environment_evaluations";
    if (j.contains("environment_evaluations")) {
      plan.environment_evaluations =
          GetInteger<int>(j.at("environment_evaluations"), "environment_evaluations");
    }
    where = "bo_batch";
    if (j.contains("bo_batch")) plan.bo_batch = GetInteger<int>(j.at("bo_batch"), "bo_batch");
    where = "bo_init_points";
    if (j.contains("bo_init_points")) {
      plan.bo_init_points = GetInteger<int>(j.at("bo_init_points"), "bo_init_points");
    }
    where = "consent";
    plan.consent = j.value("consent", plan.consent);
    where = "counterbalancing";
    const std::string counterbalancing = j.at("counterbalancing").get<std::string>();
    CRED_CHECK_ARG(counterbalancing == "latin-square" || counterbalancing == "random",
                   "counterbalancing must be \"latin-square\" or \"random\", got \""
                       << counterbalancing << "\"");
    plan.counterbalancing =
        counterbalancing == "random" ? Counterbalancing::kRandom : Counterbalancing::kLatinSquare;
    where = "tasks";
    for (const json& t : j.at("tasks")) {
      StudyTask task;
      task.name = t.at("name").get<std::string>();
      where = "tasks." + task.name;
      task.domain = t.at("domain");
      CRED_CHECK_ARG(task.domain.is_object() && task.domain.contains("name"),
                     "task '" << task.name << "': domain must be a domain config with a name");
      task.instructions = t.at("instructions").get<std::string>();
      for (const auto& [feature, weight] : t.at("instructed_w").items()) {
        task.instructed_w.emplace_back(feature, weight.get<double>());
      }
      plan.tasks.push_back(std::move(task));
      where = "tasks";
    }
    where = "conditions";
    for (const json& c : j.at("conditions")) {
      StudyCondition condition;
      condition.name = c.at("name").get<std::string>();
      condition.method = ParseMethod(c.at("method").get<std::string>());
      plan.conditions.push_back(std::move(condition));
    }
    where = "questionnaires";
    for (const json& q : j.at("questionnaires")) {
      StudyQuestionnaire questionnaire;
      questionnaire.id = q.at("id").get<std::string>();
      const std::string kind = q.at("kind").get<std::string>();
      CRED_CHECK_ARG(kind == "nasa-tlx" || kind == "likert",
                     "questionnaire '" << questionnaire.id
                                       << "': kind must be \"nasa-tlx\" or \"likert\", got \"" << kind
                                       << "\"");
      questionnaire.kind =
          kind == "nasa-tlx" ? StudyQuestionnaire::Kind::kNasaTlx : StudyQuestionnaire::Kind::kLikert;
      questionnaire.text = q.value("text", std::string());
      questionnaire.points = GetInteger<int>(q.at("points"), "questionnaires.points");
      questionnaire.low_label = q.value("low_label", questionnaire.low_label);
      questionnaire.high_label = q.value("high_label", questionnaire.high_label);
      plan.questionnaires.push_back(std::move(questionnaire));
    }
  } catch (const json::exception& e) {
    CRED_CHECK_ARG(false, "study plan: bad or missing '" << where << "': " << e.what());
  }

  CRED_CHECK_ARG(!plan.name.empty(), "study plan: name must not be empty");
  CRED_CHECK_ARG(!plan.consent.empty(), "study plan: consent must not be empty");
  CRED_CHECK_ARG(plan.participants >= 1 && plan.participants <= 10000,
                 "study plan: participants must be in 1..10000, got " << plan.participants);
  CRED_CHECK_ARG(plan.queries_per_condition >= 1 && plan.queries_per_condition <= 1000,
                 "study plan: queries_per_condition must be in 1..1000, got "
                     << plan.queries_per_condition);
  CRED_CHECK_ARG(plan.environment_evaluations >= 1 && plan.environment_evaluations <= 1000,
                 "study plan: environment_evaluations must be in 1..1000, got "
                     << plan.environment_evaluations);
  CRED_CHECK_ARG(plan.bo_batch >= 0 && plan.bo_batch <= plan.environment_evaluations,
                 "study plan: bo_batch must be in 1..environment_evaluations ("
                     << plan.environment_evaluations << "), or 0 for the runner's choice, got "
                     << plan.bo_batch);
  CRED_CHECK_ARG(plan.bo_init_points >= 0 && plan.bo_init_points <= plan.environment_evaluations,
                 "study plan: bo_init_points must be in 1..environment_evaluations ("
                     << plan.environment_evaluations << "), or 0 for the runner's choice, got "
                     << plan.bo_init_points);
  CRED_CHECK_ARG(!plan.tasks.empty(), "study plan: it needs at least one task");
  CRED_CHECK_ARG(!plan.conditions.empty(), "study plan: it needs at least one condition");
  std::set<std::string> names;
  for (const StudyTask& t : plan.tasks) {
    CRED_CHECK_ARG(!t.name.empty() && names.insert("task " + t.name).second,
                   "study plan: task names must be unique and not empty ('" << t.name << "')");
    CRED_CHECK_ARG(!t.instructions.empty(), "study plan: task '" << t.name << "' has no instructions");
    CRED_CHECK_ARG(!t.instructed_w.empty(), "study plan: task '" << t.name << "' has no instructed_w");
    double norm = 0.0;
    for (const auto& [feature, weight] : t.instructed_w) {
      CRED_CHECK_ARG(std::isfinite(weight), "study plan: task '" << t.name << "': instructed_w."
                                                                 << feature << " is not finite");
      norm += weight * weight;
    }
    CRED_CHECK_ARG(norm > 0.0, "study plan: task '" << t.name << "': instructed_w is all zeros");
  }
  for (const StudyCondition& c : plan.conditions) {
    CRED_CHECK_ARG(!c.name.empty() && names.insert("condition " + c.name).second,
                   "study plan: condition names must be unique and not empty ('" << c.name << "')");
  }
  for (const StudyQuestionnaire& q : plan.questionnaires) {
    CRED_CHECK_ARG(!q.id.empty() && names.insert("questionnaire " + q.id).second,
                   "study plan: questionnaire ids must be unique and not empty ('" << q.id << "')");
    CRED_CHECK_ARG(q.points >= 2 && q.points <= 101,
                   "study plan: questionnaire '" << q.id << "': points must be in 2..101, got "
                                                 << q.points);
    CRED_CHECK_ARG(q.kind == StudyQuestionnaire::Kind::kNasaTlx || !q.text.empty(),
                   "study plan: the Likert item '" << q.id << "' needs a text");
  }
  return plan;
}

StudyPlan StudyPlan::Load(const std::string& path) {
  std::ifstream in(path);
  CRED_CHECK_ARG(in.good(), "cannot read the study plan " << path);
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::exception& e) {
    CRED_CHECK_ARG(false, "the study plan " << path << " is not valid JSON: " << e.what());
  }
  try {
    return FromJson(j);
  } catch (const InvalidArgument& e) {
    CRED_CHECK_ARG(false, path << ": " << e.what());
  }
  return {};
}

json StudyPlan::ToJson() const {
  json tasks_json = json::array();
  for (const StudyTask& t : tasks) {
    json w = json::object();
    for (const auto& [feature, weight] : t.instructed_w) w[feature] = weight;
    tasks_json.push_back({{"name", t.name},
                          {"domain", t.domain},
                          {"instructions", t.instructions},
                          {"instructed_w", w}});
  }
  json conditions_json = json::array();
  for (const StudyCondition& c : conditions) {
    conditions_json.push_back({{"name", c.name}, {"method", MethodName(c.method)}});
  }
  json questionnaires_json = json::array();
  for (const StudyQuestionnaire& q : questionnaires) {
    questionnaires_json.push_back({{"id", q.id},
                                   {"kind", KindName(q.kind)},
                                   {"text", q.text},
                                   {"points", q.points},
                                   {"low_label", q.low_label},
                                   {"high_label", q.high_label}});
  }
  json j = {{"name", name},
            {"participants", participants},
            {"seed", seed},
            {"consent", consent},
            {"queries_per_condition", queries_per_condition},
            {"counterbalancing", CounterbalancingName(counterbalancing)},
            {"tasks", tasks_json},
            {"conditions", conditions_json},
            {"questionnaires", questionnaires_json}};
  // Only when it is not the default: a study stored before the key existed
  // has the same text, so it still resumes with its plan (StudyStore).
  if (environment_evaluations != StudyPlan{}.environment_evaluations) {
    j["environment_evaluations"] = environment_evaluations;
  }
  if (bo_batch != 0) j["bo_batch"] = bo_batch;
  if (bo_init_points != 0) j["bo_init_points"] = bo_init_points;
  return j;
}

std::vector<int> StudyPlan::ConditionOrder(int participant, int task) const {
  CRED_CHECK_ARG(participant >= 0, "participant index " << participant << " must be >= 0");
  CRED_CHECK_ARG(task >= 0 && task < static_cast<int>(tasks.size()),
                 "task index " << task << " outside 0.." << tasks.size() - 1);
  const int k = static_cast<int>(conditions.size());
  if (counterbalancing == Counterbalancing::kLatinSquare) {
    const std::vector<std::vector<int>> square = BalancedLatinSquare(k);
    return square[static_cast<size_t>(participant + task) % square.size()];
  }
  std::vector<int> order(static_cast<size_t>(k));
  for (int i = 0; i < k; ++i) order[static_cast<size_t>(i)] = i;
  const uint64_t stream = DeriveSeed(DeriveSeed(seed, static_cast<uint64_t>(participant)),
                                     static_cast<uint64_t>(task));
  uint64_t counter = 0;
  for (int i = k - 1; i > 0; --i) {
    const auto j = static_cast<int>(UniformBelow(static_cast<uint64_t>(i) + 1, stream, &counter));
    std::swap(order[static_cast<size_t>(i)], order[static_cast<size_t>(j)]);
  }
  return order;
}

std::string StudyStepKindName(StudyStepPlan::Kind kind) {
  switch (kind) {
    case StudyStepPlan::Kind::kConsent: return "consent";
    case StudyStepPlan::Kind::kInstructions: return "instructions";
    case StudyStepPlan::Kind::kSession: return "session";
    case StudyStepPlan::Kind::kQuestionnaire: return "questionnaire";
    case StudyStepPlan::Kind::kEnd: return "end";
  }
  return "?";
}

StudyStepPlan::Kind StudyStepKindFromName(const std::string& name) {
  for (const auto kind : {StudyStepPlan::Kind::kConsent, StudyStepPlan::Kind::kInstructions,
                          StudyStepPlan::Kind::kSession, StudyStepPlan::Kind::kQuestionnaire,
                          StudyStepPlan::Kind::kEnd}) {
    if (StudyStepKindName(kind) == name) return kind;
  }
  CRED_CHECK_ARG(false, "unknown study step kind '" << name << "'");
  return StudyStepPlan::Kind::kConsent;
}

std::vector<StudyStepPlan> StudyPlan::Steps(int participant) const {
  using Kind = StudyStepPlan::Kind;
  std::vector<StudyStepPlan> steps = {{Kind::kConsent, -1, -1}};
  for (int t = 0; t < static_cast<int>(tasks.size()); ++t) {
    steps.push_back({Kind::kInstructions, t, -1});
    for (const int c : ConditionOrder(participant, t)) {
      steps.push_back({Kind::kSession, t, c});
      steps.push_back({Kind::kQuestionnaire, t, c});
    }
  }
  steps.push_back({Kind::kEnd, -1, -1});
  return steps;
}

uint64_t StudyPlan::SessionSeed(int participant, int task) const {
  CRED_CHECK_ARG(participant >= 0, "participant index " << participant << " must be >= 0");
  // Stream 2^32 + p keeps these apart from the random orders' streams.
  return DeriveSeed(DeriveSeed(seed, (uint64_t{1} << 32) + static_cast<uint64_t>(participant)),
                    static_cast<uint64_t>(task));
}

Eigen::VectorXd StudyPlan::InstructedWeights(int task,
                                             const std::vector<std::string>& feature_names) const {
  CRED_CHECK_ARG(task >= 0 && task < static_cast<int>(tasks.size()),
                 "task index " << task << " outside 0.." << tasks.size() - 1);
  const StudyTask& t = tasks[static_cast<size_t>(task)];
  std::string plan_names, domain_names;
  for (const auto& [feature, weight] : t.instructed_w) plan_names += (plan_names.empty() ? "" : ", ") + feature;
  for (const std::string& f : feature_names) domain_names += (domain_names.empty() ? "" : ", ") + f;
  CRED_CHECK_ARG(t.instructed_w.size() == feature_names.size(),
                 "task '" << t.name << "': instructed_w names " << plan_names
                          << "; the domain's features are " << domain_names);
  Eigen::VectorXd w(static_cast<Eigen::Index>(feature_names.size()));
  for (size_t i = 0; i < feature_names.size(); ++i) {
    bool found = false;
    for (const auto& [feature, weight] : t.instructed_w) {
      if (feature == feature_names[i]) {
        w[static_cast<Eigen::Index>(i)] = weight;
        found = true;
      }
    }
    CRED_CHECK_ARG(found, "task '" << t.name << "': instructed_w has no weight for feature '"
                                   << feature_names[i] << "' (it names " << plan_names
                                   << "; the domain's features are " << domain_names << ")");
  }
  return w.normalized();
}

}  // namespace cred
