#pragma once
// The study runner (`cred study`, docs/study.md): takes participants through
// a study plan, each along StudyPlan::Steps — consent, then per task its
// instructions and, per condition in the participant's counterbalanced
// order, the condition's session and the questionnaires; the end.
//
// Every step is stored in the session database (common/study_store.h) when
// it is done, each condition's session being an ordinary session run by the
// whole pipeline in this process (memq://: designer, belief sampler, planner
// workers, preference collector, recorder). So a runner stopped anywhere —
// killed, interrupted, a participant who left — starts again at the first
// participant and step not done: a session cut short resumes at its next
// round (Designer::Options::resume), and nothing another participant did is
// touched.
//
// Participants are people at the web page (one server for the whole run;
// the method stays hidden) or simulated: Boltzmann-rational users with the
// task's instructed w and a β of their own, who answer the questionnaires by
// a stated rule (SimulatedQuestionnaire) or leave them empty. Simulated
// participants are marked so in the database and the report.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/domain.h"
#include "common/study_plan.h"
#include "common/study_store.h"
#include "services/preference_collector/web_page.h"
#include "services/preference_collector/web_server.h"

namespace cred {

class Designer;

// A simulated participant's questionnaire answers after a condition, from
// the rounds of its session (docs/study.md states the rule):
//   d = the mean over the rounds of |2 P(A) − 1|, P(A) the participant's
//       Boltzmann probability of answering A under the instructed w: how
//       clearly the pairs differed for them;
//   a Likert item (the ease of choosing) = 1 + round((points − 1) · d);
//   NASA-TLX mental demand, effort, frustration = 1 + round((points − 1)(1 − d)),
//   temporal demand = 1 + round((points − 1)(1 − d) / 2), physical demand = 1,
//   performance (low is good) = 1 + round((points − 1)(1 − max(0, r))), r the
//   session's final reward correlation.
std::vector<QuestionnaireAnswer> SimulatedQuestionnaire(const StudyPlan& plan, int task,
                                                        int condition, double beta,
                                                        const Eigen::VectorXd& instructed_w,
                                                        const std::vector<RoundRecord>& rounds,
                                                        int64_t utime);

class StudyRunner {
 public:
  struct Options {
    std::string db_path = "cred-study.db";
    std::string study_id;  // required: names the study in the database
    // > 0: run this many simulated participants (S01, S02, ...) and no page.
    int simulated = 0;
    // Simulated participants' β, drawn log-uniformly in [beta_min, beta_max]
    // per participant from the plan's seed.
    double beta_min = 1.0;
    double beta_max = 10.0;
    // Simulated participants: "rule" (SimulatedQuestionnaire) or "empty".
    std::string questionnaire_rule = "rule";
    // People: how many participants this run takes through the study
    // (0: until the plan's number have completed).
    int participants = 0;
    WebServer::Options web;
    int workers = 0;         // planner workers per session (0: one per core)
    int deadline_ms = 60000;  // Designer::Options::deadline_ms
    // How long the page waits for a participant to arrive, and for one step
    // (instructions, questionnaire) or query to be answered; then the run
    // stops and can be resumed.
    int arrival_timeout_ms = 3600 * 1000;
    int step_timeout_ms = 1800 * 1000;
    // Progress lines ("participant S01: tabletop, condition 2 of 3 ...").
    std::function<void(const std::string&)> progress;
  };

  struct Summary {
    int participants_completed = 0;  // in this run
    int participants_resumed = 0;    // of those, started by an earlier run
    int sessions_run = 0;
    int sessions_resumed = 0;        // continued from a stored round
    int study_participants_completed = 0;  // in the database, all runs
    bool interrupted = false;        // Interrupt() or a timeout: resumable
    std::string stopped;             // why it stopped early ("" when it finished)
  };

  // Checks the plan against its domains (instructed w names their features)
  // and opens the database (StudyStore::Open), storing the study; a study
  // of that id with another plan is a StoreConflict. Web mode starts the
  // page's server. Throws InvalidArgument on bad options.
  StudyRunner(StudyPlan plan, Options options);
  ~StudyRunner();
  StudyRunner(const StudyRunner&) = delete;
  StudyRunner& operator=(const StudyRunner&) = delete;

  // The page's address (web mode), else "".
  std::string url() const;

  Summary Run();
  // Stops the run at once, from any thread (a signal): the session under way
  // ends as interrupted, the step under way stays not done.
  void Interrupt(const std::string& why);

 private:
  struct Participant {
    StudyParticipant record;
    bool resumed = false;
  };
  // Web mode: waits for the next participant at the consent page.
  std::optional<Participant> Arrive();
  // Simulated participant `index`, enrolled (or found enrolled).
  Participant Simulated(int index);
  // Takes a participant through its steps not done; false when stopped.
  bool RunParticipant(const Participant& p, Summary* summary);
  bool RunSession(const Participant& p, const StudyStep& step, int task, int condition,
                  Summary* summary);
  // Shows a step and waits for its answer; nullopt when stopped, or after
  // timeout_ms (which stops the run when the answer is required).
  std::optional<WebStepAnswer> AskStep(WebStep step, int timeout_ms, bool required = true);
  void Enroll(const StudyParticipant& p);
  const Domain& DomainOf(int task);
  void Say(const std::string& line) const;
  bool stopping() const { return stopping_.load(); }
  void Stop(const std::string& why);

  StudyPlan plan_;
  Options options_;
  StudyStore store_;
  std::map<int, std::unique_ptr<Domain>> domains_;  // by task, made when first needed
  std::vector<Eigen::VectorXd> instructed_w_;       // per task, unit length
  std::unique_ptr<WebPage> page_;       // web mode
  std::unique_ptr<WebServer> server_;   // web mode; after page_: stops first
  int next_step_id_ = 1;
  std::atomic<bool> stopping_{false};
  mutable std::mutex mutex_;
  std::string stopped_;
  Designer* designer_ = nullptr;  // the session under way, for Interrupt
};

}  // namespace cred
