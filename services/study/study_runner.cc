#include "services/study/study_runner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "common/check.h"
#include "common/domain_fingerprint.h"
#include "common/likelihood.h"
#include "common/seed.h"
#include "common/session_config.h"
#include "domains/registry.h"
#include "services/belief_sampler/belief_sampler_service.h"
#include "services/designer/designer.h"
#include "services/designer/remote_planning_backend.h"
#include "services/planner_worker/planner_worker.h"
#include "services/preference_collector/preference_collector.h"
#include "services/recorder/recorder.h"
#include "services/wire/transport.h"

namespace cred {
namespace {

int Scaled(int points, double x) {
  return 1 + static_cast<int>(std::lround((points - 1) * std::clamp(x, 0.0, 1.0)));
}

std::string Label(char prefix, int index) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%c%02d", prefix, index + 1);
  return buf;
}

}  // namespace

std::vector<QuestionnaireAnswer> SimulatedQuestionnaire(const StudyPlan& plan, int task,
                                                        int condition, double beta,
                                                        const Eigen::VectorXd& instructed_w,
                                                        const std::vector<RoundRecord>& rounds,
                                                        int64_t utime) {
  CRED_CHECK_ARG(!rounds.empty(), "a simulated questionnaire needs the session's rounds");
  double d = 0.0;
  for (const RoundRecord& r : rounds) {
    d += std::abs(2.0 * PreferenceProbability(instructed_w, r.a.features, r.b.features, beta) - 1.0);
  }
  d /= static_cast<double>(rounds.size());
  const double r = std::max(0.0, rounds.back().accuracy.value_or(0.0));
  const std::string& task_name = plan.tasks[static_cast<size_t>(task)].name;
  const std::string& condition_name = plan.conditions[static_cast<size_t>(condition)].name;
  std::vector<QuestionnaireAnswer> answers;
  for (const StudyQuestionnaire& q : plan.questionnaires) {
    if (q.kind == StudyQuestionnaire::Kind::kLikert) {
      answers.push_back({task_name, condition_name, q.id, "rating", Scaled(q.points, d), utime});
      continue;
    }
    for (const std::string& scale : NasaTlxScales()) {
      const double x = scale == "physical demand"   ? 0.0
                       : scale == "temporal demand" ? (1.0 - d) / 2.0
                       : scale == "performance"     ? 1.0 - r
                                                    : 1.0 - d;
      answers.push_back({task_name, condition_name, q.id, scale, Scaled(q.points, x), utime});
    }
  }
  return answers;
}

StudyRunner::StudyRunner(StudyPlan plan, Options options)
    : plan_(std::move(plan)),
      options_(std::move(options)),
      store_(StudyStore::Open(options_.db_path)) {
  CRED_CHECK_ARG(!options_.study_id.empty(), "a study needs an id (--study-id)");
  CRED_CHECK_ARG(options_.simulated >= 0 && options_.simulated <= 10000,
                 "simulated participants must be in 0..10000, got " << options_.simulated);
  CRED_CHECK_ARG(options_.participants >= 0, "participants must be >= 0");
  CRED_CHECK_ARG(options_.beta_min > 0 && options_.beta_max >= options_.beta_min &&
                     std::isfinite(options_.beta_max),
                 "simulated β range [" << options_.beta_min << ", " << options_.beta_max
                                       << "] must be positive and ordered");
  CRED_CHECK_ARG(options_.questionnaire_rule == "rule" || options_.questionnaire_rule == "empty",
                 "the simulated questionnaire rule is \"rule\" or \"empty\", got \""
                     << options_.questionnaire_rule << "\"");
  CRED_CHECK_ARG(options_.arrival_timeout_ms > 0 && options_.step_timeout_ms > 0,
                 "the arrival and step timeouts must be positive");
  for (int t = 0; t < static_cast<int>(plan_.tasks.size()); ++t) {
    instructed_w_.push_back(plan_.InstructedWeights(t, DomainOf(t).feature_names()));
  }
  store_.UpsertStudy(options_.study_id, plan_, NowUtime());
  if (options_.simulated == 0) {
    WebPage::Options page;
    page.show_features = false;  // a participant judges the pictures, as in the paper
    page_ = std::make_unique<WebPage>(page);
    server_ = std::make_unique<WebServer>(*page_, options_.web);
  }
}

StudyRunner::~StudyRunner() {
  if (page_) page_->Close();
  server_.reset();
}

std::string StudyRunner::url() const { return server_ ? server_->url() : ""; }

void StudyRunner::Say(const std::string& line) const {
  if (options_.progress) options_.progress(line);
}

const Domain& StudyRunner::DomainOf(int task) {
  auto it = domains_.find(task);
  if (it == domains_.end()) {
    Say("Loading the " + plan_.tasks[static_cast<size_t>(task)].name + " task's domain...");
    it = domains_.emplace(task, MakeDomain(plan_.tasks[static_cast<size_t>(task)].domain)).first;
  }
  return *it->second;
}

void StudyRunner::Stop(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopped_.empty()) stopped_ = why;
  stopping_ = true;
  if (designer_ != nullptr) designer_->Interrupt(why);
  if (page_) page_->Close();
}

void StudyRunner::Interrupt(const std::string& why) { Stop(why); }

void StudyRunner::Enroll(const StudyParticipant& p) {
  // Session ids are readable, unique and stable across restarts; the
  // condition's name is the plan's (the participant never sees it).
  const std::vector<StudyStep> steps =
      StudyStepsFor(plan_, p.index, [&](const std::string& task, const std::string& condition) {
        return options_.study_id + "-" + p.label + "-" + task + "-" + condition;
      });
  store_.EnrollParticipant(options_.study_id, p, ConditionOrderNames(plan_, p.index), steps);
}

StudyRunner::Participant StudyRunner::Simulated(int index) {
  const std::vector<StudyParticipant> stored = store_.ListParticipants(options_.study_id);
  Participant p;
  p.record.index = index;
  p.record.label = Label('S', index);
  p.record.simulated = true;
  // Log-uniform in [beta_min, beta_max], from the plan's seed.
  const double u = static_cast<double>(DeriveSeed(plan_.seed ^ 0x5EED5EEDull, index) >> 11) * 0x1p-53;
  p.record.beta = options_.beta_min * std::pow(options_.beta_max / options_.beta_min, u);
  p.record.questionnaire_rule = options_.questionnaire_rule;
  p.record.started_utime = NowUtime();
  for (const StudyParticipant& s : stored) {
    if (s.index != index) continue;
    // Resuming keeps the stored start time.
    p.record.started_utime = s.started_utime;
    p.record.completed = s.completed;
    p.resumed = true;
    CRED_CHECK_ARG(s.simulated, "participant " << index << " ('" << s.label << "') of study '"
                                               << options_.study_id
                                               << "' is a person; simulated participants cannot "
                                                  "join a study of people");
  }
  Enroll(p.record);  // checks the rest against what is stored
  return p;
}

std::optional<WebStepAnswer> StudyRunner::AskStep(WebStep step, int timeout_ms, bool required) {
  step.id = next_step_id_++;
  const int id = step.id;
  page_->ShowStep(std::move(step));
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!stopping()) {
    if (auto answer = page_->WaitForStep(id, std::chrono::milliseconds(200))) return answer;
    if (std::chrono::steady_clock::now() > until) {
      if (!required) return std::nullopt;
      Stop("no answer on the page within " + std::to_string(timeout_ms / 1000) + " s");
    }
  }
  return std::nullopt;
}

std::optional<StudyRunner::Participant> StudyRunner::Arrive() {
  std::string error;
  for (;;) {
    WebStep consent;
    consent.kind = "consent";
    consent.title = "Welcome";
    consent.text = plan_.consent;
    consent.error = error;
    consent.button = "I agree, start";
    consent.ask_participant_id = true;
    const auto answer = AskStep(consent, options_.arrival_timeout_ms);
    if (!answer) return std::nullopt;
    const std::vector<StudyParticipant> stored = store_.ListParticipants(options_.study_id);
    Participant p;
    if (!answer->participant_id.empty()) {
      if (const auto known = store_.FindParticipant(options_.study_id, answer->participant_id)) {
        if (known->completed) {
          error = "Participant " + known->label + " has already completed the study.";
          continue;
        }
        if (known->simulated) {
          error = "Participant id " + known->label + " is taken by a simulated participant.";
          continue;
        }
        p.record = *known;
        p.resumed = true;
        Say("Participant " + p.record.label + " is back; resuming where they stopped");
        return p;
      }
    }
    // A new participant takes the next index: it picks their condition order.
    int next = 0;
    for (const StudyParticipant& s : stored) next = std::max(next, s.index + 1);
    p.record.index = next;
    p.record.label = answer->participant_id.empty() ? Label('P', next) : answer->participant_id;
    if (store_.FindParticipant(options_.study_id, p.record.label)) {
      error = "Participant id " + p.record.label + " is taken; enter yours or leave it empty.";
      continue;
    }
    p.record.simulated = false;
    p.record.started_utime = NowUtime();
    Enroll(p.record);
    Say("Participant " + p.record.label + " (number " + std::to_string(next + 1) + ") arrived");
    return p;
  }
}

bool StudyRunner::RunParticipant(const Participant& p, Summary* summary) {
  const std::string& study = options_.study_id;
  const std::vector<StudyStep> steps = store_.LoadSteps(study, p.record.index);
  const std::vector<StudyStepPlan> plan_steps = plan_.Steps(p.record.index);
  CRED_CHECK_ARG(steps.size() == plan_steps.size(),
                 "participant " << p.record.label << " has " << steps.size()
                                << " stored steps; the plan gives " << plan_steps.size());
  const int num_tasks = static_cast<int>(plan_.tasks.size());
  const int num_conditions = static_cast<int>(plan_.conditions.size());
  for (size_t i = 0; i < steps.size(); ++i) {
    const StudyStep& step = steps[i];
    const StudyStepPlan& planned = plan_steps[i];
    if (step.done()) continue;
    if (stopping()) return false;
    store_.StartStep(study, p.record.index, step.step, NowUtime());
    const std::string who = "participant " + p.record.label;
    switch (step.kind) {
      case StudyStepPlan::Kind::kConsent:
        // People agreed at arrival; simulated participants have nothing to agree to.
        break;
      case StudyStepPlan::Kind::kInstructions: {
        Say(who + ": task " + std::to_string(planned.task + 1) + " of " + std::to_string(num_tasks) +
            " (" + step.task + ")");
        if (page_) {
          WebStep instructions;
          instructions.kind = "instructions";
          instructions.title = "Task " + std::to_string(planned.task + 1) + " of " +
                               std::to_string(num_tasks);
          instructions.text = plan_.tasks[static_cast<size_t>(planned.task)].instructions +
                              "\n\nYou will be asked " + std::to_string(num_conditions) +
                              " times to answer " + std::to_string(plan_.queries_per_condition) +
                              " questions, each time followed by a short questionnaire.\n\nYour "
                              "participant id is " + p.record.label +
                              ": with it you can continue later where you stopped.";
          instructions.button = "Start";
          if (!AskStep(instructions, options_.step_timeout_ms)) return false;
        }
        break;
      }
      case StudyStepPlan::Kind::kSession:
        if (!RunSession(p, step, planned.task, planned.condition, summary)) return false;
        break;
      case StudyStepPlan::Kind::kQuestionnaire: {
        std::vector<QuestionnaireAnswer> answers;
        if (p.record.simulated) {
          if (p.record.questionnaire_rule == "rule") {
            const StudyStep& session = steps[i - 1];
            answers = SimulatedQuestionnaire(plan_, planned.task, planned.condition,
                                             p.record.beta.value_or(1.0),
                                             instructed_w_[static_cast<size_t>(planned.task)],
                                             store_.sessions().LoadRounds(session.session_id),
                                             NowUtime());
          }
        } else {
          WebStep form;
          form.kind = "questionnaire";
          form.title = "About the part you just finished";
          form.text = "Please rate the questions you were just asked.";
          for (const StudyQuestionnaire& q : plan_.questionnaires) {
            if (q.kind == StudyQuestionnaire::Kind::kLikert) {
              form.items.push_back({q.id, "rating", q.text, q.points, q.low_label, q.high_label});
            } else {
              for (const std::string& scale : NasaTlxScales()) {
                std::string label = scale;
                label[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(label[0])));
                form.items.push_back({q.id, scale, label, q.points,
                                      scale == "performance" ? "perfect" : q.low_label,
                                      scale == "performance" ? "failure" : q.high_label});
              }
            }
          }
          const auto answer = AskStep(form, options_.step_timeout_ms);
          if (!answer) return false;
          const int64_t now = NowUtime();
          for (const WebStepAnswer::Value& v : answer->values) {
            answers.push_back({step.task, step.condition, v.questionnaire, v.item, v.value, now});
          }
        }
        store_.FinishStep(study, p.record.index, step.step, NowUtime(), answers);
        continue;
      }
      case StudyStepPlan::Kind::kEnd:
        store_.FinishStep(study, p.record.index, step.step, NowUtime());
        store_.FinishParticipant(study, p.record.index, NowUtime());
        if (page_) {
          WebStep end;
          end.kind = "end";
          end.title = "Thank you!";
          end.text = "You have finished the study. Thank you for taking part.";
          end.button = "Finish";
          // Everything is stored; the click only tells that it was seen, and
          // a participant who leaves without it holds up nobody for long.
          AskStep(end, 60 * 1000, /*required=*/false);
        }
        continue;
    }
    store_.FinishStep(study, p.record.index, step.step, NowUtime());
  }
  return true;
}

bool StudyRunner::RunSession(const Participant& p, const StudyStep& step, int task, int condition,
                             Summary* summary) {
  const Domain& domain = DomainOf(task);
  SessionConfig config;
  config.session_id = step.session_id;
  config.domain = plan_.tasks[static_cast<size_t>(task)].domain;
  config.rounds = plan_.queries_per_condition;
  config.seed = plan_.SessionSeed(p.record.index, task);
  config.generator.method = plan_.conditions[static_cast<size_t>(condition)].method;
  config.generator.seed = config.seed;
  config.belief.beta = domain.likelihood_beta();
  config.generator.beta = config.belief.beta;
  // The instructed w is the ground truth of the reward correlation; a
  // simulated participant also answers by it.
  config.user.w = instructed_w_[static_cast<size_t>(task)];
  if (p.record.simulated) {
    config.user.kind = UserConfig::Kind::kSimulated;
    config.user.preset = "custom";
    config.user.beta = p.record.beta.value_or(0.0);
    config.user.seed = DeriveSeed(config.seed, static_cast<uint64_t>(condition));
  } else {
    config.user.kind = UserConfig::Kind::kWeb;
    config.user.preset = "web";
  }
  const int workers = options_.workers > 0
                          ? options_.workers
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  config.generator.environment_evaluations = plan_.environment_evaluations;
  config.generator.bo_batch =
      plan_.bo_batch > 0 ? plan_.bo_batch : BoBatchForWorkers(workers, config.generator);
  config.generator.bayesian_optimization.init_points =
      plan_.bo_init_points > 0 ? plan_.bo_init_points
                               : BoInitPointsForWorkers(workers, config.generator);
  config.Validate();

  // A session cut short by an earlier run goes on from its stored rounds.
  std::vector<Designer::RoundReport> resume;
  if (const auto stored = store_.sessions().LoadSession(config.session_id)) {
    if (stored->status == SessionStatus::kCompleted) return true;
    config = SessionConfig::FromJson(nlohmann::json::parse(stored->config_json));
    resume = Designer::ReportsFromStore(store_.sessions().LoadRounds(config.session_id));
    for (size_t i = 0; i < resume.size(); ++i) {
      if (resume[i].round != static_cast<int>(i) + 1) {
        resume.resize(i);  // rounds after a gap are planned again
        break;
      }
    }
  }
  Say("participant " + p.record.label + ": " + step.task + ", condition " +
      std::to_string(condition + 1) + " (" + step.condition + "): " +
      (resume.empty() ? "session " : "resuming session ") + config.session_id +
      (resume.empty() ? "" : " after round " + std::to_string(resume.size())));

  const std::string fingerprint = DomainFingerprint(domain);
  LcmTransport transport(LcmTransport::Options{});  // memq://, this process only
  Recorder::Options recorder_options;
  recorder_options.db_path = options_.db_path;
  Recorder recorder(transport, recorder_options);
  BeliefSamplerService sampler(transport, BeliefSamplerService::Options());
  PreferenceCollector::Options collector_options;
  if (!p.record.simulated) {
    collector_options.mode = PreferenceCollector::Options::Mode::kWeb;
    collector_options.shared_page = page_.get();
  }
  PreferenceCollector collector(transport, collector_options);
  std::vector<std::unique_ptr<PlannerWorker>> planner_workers;
  for (int i = 0; i < workers; ++i) {
    PlannerWorker::Options worker_options;
    worker_options.worker_id = "worker-" + std::to_string(i);
    worker_options.fingerprint = fingerprint;
    planner_workers.push_back(std::make_unique<PlannerWorker>(transport, domain, worker_options));
  }
  RemotePlanningBackend::Options backend_options;
  backend_options.domain = domain.name();
  backend_options.fingerprint = fingerprint;
  backend_options.no_worker_timeout_ms = options_.deadline_ms;
  RemotePlanningBackend backend(transport, backend_options);
  Designer::Options designer_options;
  designer_options.config = config;
  designer_options.fingerprint = fingerprint;
  designer_options.deadline_ms = options_.deadline_ms;
  designer_options.answer_timeout_ms = p.record.simulated ? 0 : options_.step_timeout_ms;
  designer_options.resume = resume;
  designer_options.summary_keeps_paths = false;
  const std::string who = "  " + p.record.label + " round ";
  Designer designer(transport, domain, backend, designer_options,
                    [this, who](const Designer::RoundReport& r) {
                      Say(who + std::to_string(r.round) + ": answer " + (r.answer > 0 ? "A" : "B") +
                          (r.accuracy ? ", reward correlation " + std::to_string(*r.accuracy)
                                      : std::string()));
                    });
  transport.Start();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return false;
    designer_ = &designer;
  }
  designer.Start();
  const Designer::Summary result = designer.Wait(std::numeric_limits<int>::max());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    designer_ = nullptr;
  }
  recorder.Flush();
  transport.Stop();
  ++summary->sessions_run;
  if (!resume.empty()) ++summary->sessions_resumed;
  if (!result.completed) {
    Stop("session " + config.session_id + ": " + result.error);
    return false;
  }
  return true;
}

StudyRunner::Summary StudyRunner::Run() {
  Summary summary;
  const auto count_completed = [&] {
    int n = 0;
    for (const StudyParticipant& s : store_.ListParticipants(options_.study_id)) n += s.completed;
    return n;
  };
  if (options_.simulated > 0) {
    for (int i = 0; i < options_.simulated && !stopping(); ++i) {
      const Participant p = Simulated(i);
      if (p.record.completed) continue;
      Say("Participant " + p.record.label + " (simulated, β = " +
          std::to_string(*p.record.beta) + ")" + (p.resumed ? ": resuming" : ""));
      if (!RunParticipant(p, &summary)) break;
      ++summary.participants_completed;
      if (p.resumed) ++summary.participants_resumed;
    }
  } else {
    for (;;) {
      if (stopping()) break;
      const int done = count_completed();
      if (options_.participants > 0 ? summary.participants_completed >= options_.participants
                                    : done >= plan_.participants) {
        break;
      }
      const auto p = Arrive();
      if (!p) break;
      if (!RunParticipant(*p, &summary)) break;
      ++summary.participants_completed;
      if (p->resumed) ++summary.participants_resumed;
    }
    if (!stopping()) {
      page_->ShowEnd("The study is complete. Thank you!");
      page_->WaitUntilEndSeen(std::chrono::seconds(3));
    }
  }
  summary.study_participants_completed = count_completed();
  std::lock_guard<std::mutex> lock(mutex_);
  summary.interrupted = stopping_;
  summary.stopped = stopped_;
  return summary;
}

}  // namespace cred
