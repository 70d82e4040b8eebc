// cred-report: turns cred-experiment's CSV into the paper's figure layout —
// accuracy versus round, mean and 95 % confidence band across users (and
// seeds), one panel per experiment: baselines (CRED, RR, MBP), ablations
// (CRED, CR, MBP-ED), domain randomisation (CRED, RR-DR, MBP-DR, CR-DR) — as
// PNG and SVG through gnuplot, plus a Markdown table per method: final
// accuracy, rounds to reach 0.9 and 0.95, query-generation time per round,
// and, from CSVs that have the columns, the final trajectory accuracy (r over
// real trajectories) and the number of rounds whose pair had equal features.
//
// cred-report --study: a user study's analysis from its session database
// (docs/study.md) — per task, measure (reward correlation, raw TLX, each
// Likert item) and condition the median and IQR, and for each pair of
// conditions a paired Wilcoxon signed-rank test with Holm–Bonferroni
// correction, as Markdown tables and box plots.

#include <CLI/CLI.hpp>
#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "common/method.h"
#include "common/parse_flags.h"
#include "common/statistics.h"
#include "common/study_store.h"

namespace cred {
namespace {

struct ReportFlags {
  std::string csv;
  std::string out;  // output prefix
  std::string title;  // "": the domain, from the session ids
  int checkpoint = 16;
  bool plot = true;
  // --study: the user study's analysis from a session database.
  bool study = false;
  std::string db;
  std::string study_id;  // "": the only study in db
};

// Two-sided 95 % quantile of Student's t with df degrees of freedom: the
// table for df ≤ 30, the Cornish–Fisher expansion around the normal beyond
// (error < 1e-4 there).
double TQuantile975(int df) {
  static const double kTable[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                                  2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                                  2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                                  2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  CRED_CHECK_ARG(df >= 1, "t quantile needs df >= 1, got " << df);
  if (df <= 30) return kTable[df - 1];
  const double z = 1.959964, n = df;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n);
}

struct Stat {
  int n = 0;
  double mean = 0, half_width = 0;  // 95 % CI: mean ± half_width
};

Stat Summarise(const std::vector<double>& x) {
  Stat s;
  s.n = static_cast<int>(x.size());
  if (s.n == 0) return s;
  for (double v : x) s.mean += v;
  s.mean /= s.n;
  if (s.n >= 2) {
    double ss = 0;
    for (double v : x) ss += (v - s.mean) * (v - s.mean);
    s.half_width = TQuantile975(s.n - 1) * std::sqrt(ss / (s.n - 1) / s.n);
  }
  return s;
}

struct MethodResults {
  std::map<int, std::vector<double>> accuracy;  // round -> one per session
  // From CSVs that have the columns (cred-experiment's since schema 4).
  std::map<int, std::vector<double>> trajectory_accuracy;
  int equal_feature_pairs = 0;
  double generation_ms_sum = 0;
  int generation_count = 0;
  std::map<std::string, int> sessions;  // session id -> rounds seen
};

// What the CSV says besides the methods' results.
struct Experiment {
  std::map<std::string, MethodResults> results;  // by method name
  std::set<std::string> domains;                 // from the session ids
  std::set<std::string> users, seeds;
};

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

Experiment ReadCsv(const std::string& path) {
  std::ifstream in(path);
  CRED_CHECK_ARG(in, "cannot read " << path);
  std::string line;
  CRED_CHECK_ARG(std::getline(in, line), path << " is empty");
  const std::vector<std::string> header = SplitCsvLine(line);
  auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    CRED_CHECK_ARG(it != header.end(), path << " has no column '" << name << "'");
    return static_cast<size_t>(it - header.begin());
  };
  const size_t c_session = column("session_id"), c_method = column("method"),
               c_round = column("round"), c_accuracy = column("accuracy"),
               c_generation = column("generation_ms"), c_user = column("user"),
               c_seed = column("seed");
  // Optional: absent from CSVs written before they were added.
  auto optional_column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? std::string::npos : static_cast<size_t>(it - header.begin());
  };
  const size_t c_trajectory_accuracy = optional_column("trajectory_accuracy"),
               c_equal = optional_column("equal_features");
  Experiment experiment;
  std::map<std::string, MethodResults>& results = experiment.results;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsvLine(line);
    CRED_CHECK_ARG(cells.size() == header.size(),
                   path << ":" << line_number << ": " << cells.size() << " cells, the header has "
                        << header.size());
    try {
      const int round = std::stoi(cells[c_round]);
      const double accuracy = std::stod(cells[c_accuracy]);
      const double generation_ms = std::stod(cells[c_generation]);
      CRED_CHECK_ARG(round >= 1 && std::isfinite(accuracy) && std::isfinite(generation_ms),
                     "round < 1 or a non-finite value");
      const std::string method = MethodName(ParseMethod(cells[c_method]));
      MethodResults& m = results[method];
      // cred-experiment's ids are <domain>-<method>-<user>-s<seed>.
      const size_t at = cells[c_session].find("-" + method + "-");
      if (at != std::string::npos) experiment.domains.insert(cells[c_session].substr(0, at));
      experiment.users.insert(cells[c_user]);
      experiment.seeds.insert(cells[c_seed]);
      m.accuracy[round].push_back(accuracy);
      if (c_trajectory_accuracy != std::string::npos) {
        const double r = std::stod(cells[c_trajectory_accuracy]);
        CRED_CHECK_ARG(std::isfinite(r), "a non-finite trajectory_accuracy");
        m.trajectory_accuracy[round].push_back(r);
      }
      if (c_equal != std::string::npos) m.equal_feature_pairs += std::stoi(cells[c_equal]);
      m.generation_ms_sum += generation_ms;
      ++m.generation_count;
      ++m.sessions[cells[c_session]];
    } catch (const InvalidArgument&) {
      throw;
    } catch (const std::exception& e) {
      CRED_CHECK_ARG(false, path << ":" << line_number << ": not a number: " << e.what());
    }
  }
  CRED_CHECK_ARG(!results.empty(), path << " has no rows");
  return experiment;
}

struct Panel {
  std::string title;
  std::vector<Method> methods;
};

const std::vector<Panel>& Panels() {
  static const std::vector<Panel> kPanels = {
      {"Baselines", {Method::kCred, Method::kRr, Method::kMbp}},
      {"Ablations", {Method::kCred, Method::kCr, Method::kMbpEd}},
      {"Domain randomisation", {Method::kCred, Method::kRrDr, Method::kMbpDr, Method::kCrDr}}};
  return kPanels;
}

const char* Colour(Method m) {
  switch (m) {
    case Method::kCred: return "#d62728";
    case Method::kCr: return "#1f77b4";
    case Method::kCrDr: return "#17becf";
    case Method::kRr: return "#2ca02c";
    case Method::kRrDr: return "#bcbd22";
    case Method::kMbp: return "#9467bd";
    case Method::kMbpEd: return "#ff7f0e";
    case Method::kMbpDr: return "#8c564b";
  }
  return "#000000";
}

std::string Basename(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

bool GnuplotHasTerminal(const std::string& terminal) {
  FILE* p = popen("gnuplot -e 'set terminal' 2>&1", "r");
  if (p == nullptr) return false;
  std::string text;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  pclose(p);
  return text.find(" " + terminal + " ") != std::string::npos;
}

// Writes <out>.dat (one gnuplot data block per method: round, mean, low,
// high) and <out>.gp (the script for both pictures); returns the methods in
// block order.
// "lunar-lander" -> "Lunar Lander".
std::string DomainTitle(const std::set<std::string>& domains) {
  if (domains.size() != 1) return "CRED";
  std::string title = *domains.begin();
  bool word_start = true;
  for (char& c : title) {
    if (c == '-' || c == '_') {
      c = ' ';
      word_start = true;
    } else if (word_start) {
      c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      word_start = false;
    }
  }
  return title;
}

std::vector<std::string> WritePlotFiles(const ReportFlags& flags, const Experiment& experiment,
                                        const std::string& png_terminal) {
  const std::map<std::string, MethodResults>& results = experiment.results;
  std::vector<std::string> order;
  {
    std::ofstream dat(flags.out + ".dat");
    CRED_CHECK_ARG(dat, "cannot write " << flags.out << ".dat");
    dat << "# round  mean  low  high  (95 % confidence band across sessions)\n";
    for (const auto& [method, m] : results) {
      dat << "# " << method << "\n";
      for (const auto& [round, values] : m.accuracy) {
        const Stat s = Summarise(values);
        // A correlation's band is clipped to what a correlation can be.
        dat << round << ' ' << s.mean << ' ' << std::max(-1.0, s.mean - s.half_width) << ' '
            << std::min(1.0, s.mean + s.half_width) << '\n';
      }
      dat << "\n\n";
      order.push_back(method);
    }
  }
  int max_round = 1;
  for (const auto& [method, m] : results) max_round = std::max(max_round, m.accuracy.rbegin()->first);
  const std::string data = Basename(flags.out) + ".dat";
  // Only panels with a method besides CRED in the results; the others are
  // named in the title.
  const auto has = [&](Method m) { return results.count(MethodName(m)) > 0; };
  std::vector<const Panel*> panels;
  std::string left_out;
  for (const Panel& panel : Panels()) {
    if (std::any_of(panel.methods.begin() + 1, panel.methods.end(), has)) {
      panels.push_back(&panel);
    } else {
      left_out += (left_out.empty() ? "" : ", ") + panel.title;
    }
  }
  if (panels.empty()) panels.push_back(&Panels().front());  // CRED alone
  const std::string title = flags.title.empty() ? DomainTitle(experiment.domains) : flags.title;
  std::ostringstream body;
  body << "set multiplot layout 1," << panels.size() << " title \"" << title
       << ": reward accuracy, mean and 95 % confidence band across " << experiment.users.size()
       << (experiment.users.size() == 1 ? " user" : " users") << " x " << experiment.seeds.size()
       << (experiment.seeds.size() == 1 ? " seed" : " seeds")
       << (left_out.empty() ? "" : " (not run: " + left_out + ")") << "\"\n"
       << "set xlabel 'round'\nset ylabel 'accuracy (Pearson r)'\nset grid\n"
       << "set xrange [1:" << max_round << "]\nset yrange [*:1]\nset key bottom right\n"
       // Rounds are whole: ticks on integers only.
       << "set xtics " << std::max(1, (max_round + 9) / 10) << "\nset format x '%.0f'\n"
       << "set style fill transparent solid 0.2 noborder\n";
  for (const Panel* panel_ptr : panels) {
    const Panel& panel = *panel_ptr;
    body << "set title '" << panel.title << "'\nplot ";
    bool first = true;
    for (Method method : panel.methods) {
      const auto it = std::find(order.begin(), order.end(), MethodName(method));
      if (it == order.end()) continue;
      const long index = it - order.begin();
      body << (first ? "" : ", \\\n     ") << "'" << data << "' index " << index
           << " using 1:3:4 with filledcurves lc rgb '" << Colour(method) << "' notitle, '"
           << data << "' index " << index << " using 1:2 with lines lw 2 lc rgb '"
           << Colour(method) << "' title '" << MethodName(method) << "'";
      first = false;
    }
    if (first) body << "NaN notitle";  // cannot happen: CRED alone has its panel
    body << "\n";
  }
  body << "unset multiplot\n";
  const std::string stem = Basename(flags.out);
  std::ofstream gp(flags.out + ".gp");
  CRED_CHECK_ARG(gp, "cannot write " << flags.out << ".gp");
  gp << "# Regenerate the figures from " << data << ": cd to this directory, gnuplot " << stem
     << ".gp\n"
     << "set terminal " << png_terminal << " size 1650,500\nset output '" << stem << ".png'\n"
     << body.str() << "set terminal svg size 1650,500 dynamic\nset output '" << stem
     << ".svg'\n"
     << body.str();
  return order;
}

std::string Table(const ReportFlags& flags, const Experiment& experiment) {
  const std::map<std::string, MethodResults>& results = experiment.results;
  auto reached = [](const MethodResults& m, double threshold) {
    for (const auto& [round, values] : m.accuracy) {
      if (Summarise(values).mean >= threshold) return std::to_string(round);
    }
    return std::string("not reached");
  };
  std::ostringstream t;
  char buf[256];
  t << "| method | sessions | final round | final accuracy (mean ± 95 % CI) | accuracy at round "
    << flags.checkpoint << " | first round with mean ≥ 0.9 | mean ≥ 0.95 | query generation "
    << "(ms per round) | final trajectory accuracy | pairs with equal features |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (Method method : AllMethods()) {
    const auto it = results.find(MethodName(method));
    if (it == results.end()) continue;
    const MethodResults& m = it->second;
    const auto& [final_round, final_values] = *m.accuracy.rbegin();
    const Stat final_stat = Summarise(final_values);
    const auto at = m.accuracy.find(flags.checkpoint);
    std::string checkpoint = "—";
    if (at != m.accuracy.end()) {
      const Stat s = Summarise(at->second);
      std::snprintf(buf, sizeof buf, "%.3f ± %.3f", s.mean, s.half_width);
      checkpoint = buf;
    }
    std::string trajectory = "—", equal = "—";
    if (!m.trajectory_accuracy.empty()) {
      const Stat s = Summarise(m.trajectory_accuracy.rbegin()->second);
      std::snprintf(buf, sizeof buf, "%.3f ± %.3f", s.mean, s.half_width);
      trajectory = buf;
      equal = std::to_string(m.equal_feature_pairs);
    }
    std::snprintf(buf, sizeof buf,
                  "| %s | %zu | %d | %.3f ± %.3f | %s | %s | %s | %.0f | %s | %s |\n",
                  it->first.c_str(), m.sessions.size(), final_round, final_stat.mean,
                  final_stat.half_width, checkpoint.c_str(), reached(m, 0.9).c_str(),
                  reached(m, 0.95).c_str(), m.generation_ms_sum / m.generation_count,
                  trajectory.c_str(), equal.c_str());
    t << buf;
  }
  return t.str();
}

int Run(const ReportFlags& flags) {
  const Experiment experiment = ReadCsv(flags.csv);
  const std::string table = Table(flags, experiment);
  {
    std::ofstream md(flags.out + ".md");
    CRED_CHECK_ARG(md, "cannot write " << flags.out << ".md");
    md << table;
  }
  std::printf("%s", table.c_str());
  if (!flags.plot) return 0;
  // pngcairo draws antialiased lines; Debian's gnuplot-nox may lack it.
  const std::string png = GnuplotHasTerminal("pngcairo") ? "pngcairo" : "png truecolor";
  WritePlotFiles(flags, experiment, png);
  const auto slash = flags.out.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : flags.out.substr(0, slash);
  const std::string command =
      "cd '" + dir + "' && gnuplot '" + Basename(flags.out) + ".gp'";
  const int status = std::system(command.c_str());
  if (status != 0) {
    // No half-drawn picture is left for someone to mistake for a result.
    std::remove((flags.out + ".png").c_str());
    std::remove((flags.out + ".svg").c_str());
  }
  CRED_CHECK_ARG(status == 0, "gnuplot failed (exit status " << status << "): " << command
                                   << "; no picture written (the script is " << flags.out
                                   << ".gp)");
  std::fprintf(stderr, "cred-report: %s.png, %s.svg, table %s.md\n", flags.out.c_str(),
               flags.out.c_str(), flags.out.c_str());
  return 0;
}


// ---- cred-report --study: the user study's analysis (docs/study.md) ----

// One measure of one task: a value per participant (by index) and condition.
struct StudyMeasure {
  std::string name;   // "reward correlation", "raw TLX", or a Likert questionnaire's id
  std::string axis;   // the figure's y label
  double low = 0, high = 1;  // the scale's range, for the figure's y axis
  // The values the signed-rank test sees are value * test_scale: raw TLX is
  // tested on the sum of its six scales, whose ranks are the mean's, so that
  // ties between differences stay exact (in doubles 13/6 − 10/6 is not
  // −(9/6 − 12/6), and WilcoxonSignedRank ties only equal doubles). (s/6)·6
  // is s exactly for integers of this size.
  double test_scale = 1;
  std::vector<std::map<int, double>> values;  // [condition] participant -> value
};

struct StudyTaskResults {
  std::string task;
  std::vector<StudyMeasure> measures;  // only those with data
  std::vector<std::string> left_out;   // measures without any value
};

struct StudyData {
  std::string id;
  StudyPlan plan;
  std::vector<StudyParticipant> participants;
  std::vector<StudyTaskResults> tasks;  // the plan's task order
};

std::string ChooseStudy(const StudyStore& store, const ReportFlags& flags) {
  const std::vector<std::string> studies = store.ListStudies();
  if (!flags.study_id.empty()) {
    CRED_CHECK_ARG(std::find(studies.begin(), studies.end(), flags.study_id) != studies.end(),
                   flags.db << " has no study '" << flags.study_id << "'");
    return flags.study_id;
  }
  CRED_CHECK_ARG(!studies.empty(), flags.db << " holds no study");
  std::string all;
  for (const std::string& s : studies) all += (all.empty() ? "" : ", ") + s;
  CRED_CHECK_ARG(studies.size() == 1,
                 flags.db << " holds " << studies.size() << " studies (" << all
                          << "): choose one with --study-id");
  return studies.front();
}

StudyData ReadStudy(const ReportFlags& flags) {
  const StudyStore store = StudyStore::OpenReadOnly(flags.db);
  StudyData data;
  data.id = ChooseStudy(store, flags);
  data.plan = *store.LoadStudy(data.id);
  data.participants = store.ListParticipants(data.id);
  const StudyPlan& plan = data.plan;
  const size_t conditions = plan.conditions.size();
  int tlx_count = 0;
  for (const StudyQuestionnaire& q : plan.questionnaires) {
    tlx_count += q.kind == StudyQuestionnaire::Kind::kNasaTlx;
  }
  for (const StudyTask& task : plan.tasks) {
    StudyTaskResults results;
    results.task = task.name;
    // Measures in the figure's order: reward correlation, then the questionnaires'.
    std::vector<StudyMeasure> measures(1 + plan.questionnaires.size());
    measures[0].name = "reward correlation";
    measures[0].axis = "reward correlation (Pearson r)";
    measures[0].low = -1;
    for (size_t q = 0; q < plan.questionnaires.size(); ++q) {
      const StudyQuestionnaire& questionnaire = plan.questionnaires[q];
      StudyMeasure& m = measures[q + 1];
      if (questionnaire.kind == StudyQuestionnaire::Kind::kNasaTlx) {
        m.name = tlx_count == 1 ? "raw TLX" : "raw TLX (" + questionnaire.id + ")";
        m.axis = "raw TLX (1.." + std::to_string(questionnaire.points) + ")";
        m.test_scale = static_cast<double>(NasaTlxScales().size());
      } else {
        m.name = questionnaire.id;
        m.axis = questionnaire.id + " (1.." + std::to_string(questionnaire.points) + ")";
      }
      m.low = 1;
      m.high = questionnaire.points;
    }
    for (StudyMeasure& m : measures) m.values.resize(conditions);
    for (const StudyParticipant& p : data.participants) {
      const std::vector<QuestionnaireAnswer> answers = store.LoadAnswers(data.id, p.index);
      for (const StudyStep& step : store.LoadSteps(data.id, p.index)) {
        if (step.kind != StudyStepPlan::Kind::kSession || step.task != task.name) continue;
        const auto c_it = std::find_if(plan.conditions.begin(), plan.conditions.end(),
                                       [&](const StudyCondition& c) { return c.name == step.condition; });
        if (c_it == plan.conditions.end() || step.session_id.empty()) continue;
        const size_t c = static_cast<size_t>(c_it - plan.conditions.begin());
        // The reward learnt by the end of the condition: the latest round that has one.
        const std::vector<RoundRecord> rounds = store.sessions().LoadRounds(step.session_id);
        for (auto r = rounds.rbegin(); r != rounds.rend(); ++r) {
          if (r->accuracy) {
            measures[0].values[c][p.index] = *r->accuracy;
            break;
          }
        }
        for (size_t q = 0; q < plan.questionnaires.size(); ++q) {
          const StudyQuestionnaire& questionnaire = plan.questionnaires[q];
          std::map<std::string, int> items;
          for (const QuestionnaireAnswer& a : answers) {
            if (a.task == task.name && a.condition == step.condition &&
                a.questionnaire == questionnaire.id) {
              items[a.item] = a.value;
            }
          }
          if (questionnaire.kind == StudyQuestionnaire::Kind::kNasaTlx) {
            double sum = 0;
            bool complete = true;
            for (const std::string& scale : NasaTlxScales()) {
              const auto it = items.find(scale);
              complete = complete && it != items.end();
              if (it != items.end()) sum += it->second;
            }
            if (complete) measures[q + 1].values[c][p.index] = sum / NasaTlxScales().size();
          } else if (const auto it = items.find("rating"); it != items.end()) {
            measures[q + 1].values[c][p.index] = it->second;
          }
        }
      }
    }
    for (StudyMeasure& m : measures) {
      const bool any = std::any_of(m.values.begin(), m.values.end(),
                                   [](const std::map<int, double>& v) { return !v.empty(); });
      if (any) {
        results.measures.push_back(std::move(m));
      } else {
        results.left_out.push_back(m.name);
      }
    }
    data.tasks.push_back(std::move(results));
  }
  return data;
}

// The p-quantile of x by R's default (type 7): linear interpolation between
// the order statistics at h = (n − 1)p.
double Quantile(std::vector<double> x, double p) {
  std::sort(x.begin(), x.end());
  const double h = (static_cast<double>(x.size()) - 1) * p;
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, x.size() - 1);
  return x[lo] + (h - static_cast<double>(lo)) * (x[hi] - x[lo]);
}

struct ConditionSummary {
  int n = 0;
  double min = 0, q1 = 0, median = 0, q3 = 0, max = 0;
};

ConditionSummary SummariseCondition(const std::map<int, double>& values) {
  ConditionSummary s;
  std::vector<double> x;
  for (const auto& [participant, v] : values) x.push_back(v);
  s.n = static_cast<int>(x.size());
  if (x.empty()) return s;
  s.min = *std::min_element(x.begin(), x.end());
  s.max = *std::max_element(x.begin(), x.end());
  s.q1 = Quantile(x, 0.25);
  s.median = Quantile(x, 0.5);
  s.q3 = Quantile(x, 0.75);
  return s;
}

struct PairTest {
  size_t a = 0, b = 0;  // conditions; differences are a − b
  int paired = 0;       // participants with both values
  WilcoxonResult result;
  double holm = 1;
};

// Every pair of conditions with a paired participant, Holm-adjusted over them.
std::vector<PairTest> PairTests(const StudyMeasure& m) {
  std::vector<PairTest> tests;
  for (size_t a = 0; a < m.values.size(); ++a) {
    for (size_t b = a + 1; b < m.values.size(); ++b) {
      std::vector<double> x, y;
      for (const auto& [participant, v] : m.values[a]) {
        const auto it = m.values[b].find(participant);
        if (it == m.values[b].end()) continue;
        x.push_back(v * m.test_scale);
        y.push_back(it->second * m.test_scale);
      }
      PairTest t;
      t.a = a;
      t.b = b;
      t.paired = static_cast<int>(x.size());
      if (x.empty()) continue;  // nothing to test; not counted by the correction
      t.result = WilcoxonSignedRank(x, y);
      tests.push_back(t);
    }
  }
  if (tests.empty()) return tests;
  std::vector<double> p;
  for (const PairTest& t : tests) p.push_back(t.result.p_value);
  const std::vector<double> holm = HolmBonferroni(p);
  for (size_t i = 0; i < tests.size(); ++i) tests[i].holm = holm[i];
  return tests;
}

int CountSimulated(const StudyData& data) {
  return static_cast<int>(std::count_if(data.participants.begin(), data.participants.end(),
                                        [](const StudyParticipant& p) { return p.simulated; }));
}

std::string StudyTables(const StudyData& data) {
  const StudyPlan& plan = data.plan;
  const int simulated = CountSimulated(data);
  const int completed =
      static_cast<int>(std::count_if(data.participants.begin(), data.participants.end(),
                                     [](const StudyParticipant& p) { return p.completed; }));
  std::ostringstream t;
  char buf[512];
  t << "# " << plan.name << " (study '" << data.id << "')\n\n"
    << data.participants.size() << " participants (" << completed << " completed, " << simulated
    << " simulated; planned " << plan.participants << ").\n";
  if (simulated > 0) {
    t << "\n**Simulated participants**: " << simulated << " of " << data.participants.size()
      << " are simulated, so these results are not people's.\n";
  }
  t << "\nMedian and IQR (25th–75th percentile, R's quantile type 7) per condition; n counts the "
       "participants with a value. Reward correlation: the accuracy (Pearson r) of the last round "
       "with one in the condition's session; raw TLX: the mean of the six NASA-TLX scales "
       "(only with all six answered); Likert items by questionnaire id. Pairs: two-sided "
       "Wilcoxon signed-rank test on the participants with both values (difference first − "
       "second; zero differences dropped, n counts the rest; exact for n ≤ 25), Holm–Bonferroni "
       "over the pairs of each task and measure.\n";
  for (const StudyTaskResults& task : data.tasks) {
    t << "\n## Task: " << task.task << "\n\n"
      << "| measure | condition | n | median | IQR |\n|---|---|---|---|---|\n";
    for (const StudyMeasure& m : task.measures) {
      for (size_t c = 0; c < m.values.size(); ++c) {
        const ConditionSummary s = SummariseCondition(m.values[c]);
        if (s.n == 0) {
          std::snprintf(buf, sizeof buf, "| %s | %s | 0 | — | — |\n", m.name.c_str(),
                        plan.conditions[c].name.c_str());
        } else {
          std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.3f | %.3f–%.3f |\n", m.name.c_str(),
                        plan.conditions[c].name.c_str(), s.n, s.median, s.q1, s.q3);
        }
        t << buf;
      }
    }
    t << "\n| measure | pair | participants | n | W+ | p | Holm p |\n|---|---|---|---|---|---|---|\n";
    for (const StudyMeasure& m : task.measures) {
      for (const PairTest& p : PairTests(m)) {
        std::snprintf(buf, sizeof buf, "| %s | %s vs %s | %d | %d | %.1f | %.4f | %.4f |\n",
                      m.name.c_str(), plan.conditions[p.a].name.c_str(),
                      plan.conditions[p.b].name.c_str(), p.paired, p.result.n, p.result.w_plus,
                      p.result.p_value, p.holm);
        t << buf;
      }
    }
    for (const std::string& name : task.left_out) t << "\nNo data for " << name << ": left out.\n";
  }
  return t.str();
}

// Writes text to path through a temporary file beside it and a rename, so
// path holds either the old content or all of the new.
void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    CRED_CHECK_ARG(out, "cannot write " << tmp);
    out << text;
    out.close();
    CRED_CHECK_ARG(out, "cannot write " << tmp);
  }
  CRED_CHECK_ARG(std::rename(tmp.c_str(), path.c_str()) == 0,
                 "cannot rename " << tmp << " to " << path);
}

// A gnuplot double-quoted string of s; its line breaks stay line breaks.
std::string GnuplotQuote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '\n') {
      q += "\\n";
      continue;
    }
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

// The box plots: the whiskers span min..max, the box the quartiles, the bar
// the median, all as in the table; the points are the participants.
void PlotStudy(const ReportFlags& flags, const StudyData& data, const std::string& png_terminal) {
  const StudyPlan& plan = data.plan;
  // The data, script and pictures are made in a fresh directory beside the
  // output (so the renames stay on one file system) and removed after.
  std::string work = flags.out + ".plot-XXXXXX";
  CRED_CHECK_ARG(mkdtemp(work.data()) != nullptr, "cannot make a directory " << work);
  struct RemoveDir {
    std::string path;
    ~RemoveDir() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  } remove_work{work};
  // One column per measure that has data in some task, one row per task
  // with data; a task's missing measure leaves its panel empty.
  std::vector<std::string> columns;
  size_t rows = 0;
  for (const StudyTaskResults& task : data.tasks) {
    rows += !task.measures.empty();
    for (const StudyMeasure& m : task.measures) {
      if (std::find(columns.begin(), columns.end(), m.name) == columns.end()) {
        columns.push_back(m.name);
      }
    }
  }
  std::ostringstream body;
  const int simulated = CountSimulated(data);
  const std::string title = flags.title.empty() ? plan.name : flags.title;
  body << "set multiplot layout " << rows << "," << columns.size() << " title "
       << GnuplotQuote(title + "\n" + std::to_string(data.participants.size()) + " participants" +
                       (simulated > 0 ? " (" + std::to_string(simulated) +
                                            " simulated participants, not people)"
                                      : "") +
                       "; box: quartiles, bar: median, whiskers: min to max")
       << "\nset grid ytics\nset key off\nset style fill solid 0.25 border\nset boxwidth 0.4\n"
       << "set xrange [0.5:" << plan.conditions.size() + 0.5 << "]\nset xtics (";
  for (size_t c = 0; c < plan.conditions.size(); ++c) {
    body << (c == 0 ? "" : ", ") << GnuplotQuote(plan.conditions[c].name) << " " << c + 1;
  }
  body << ")\n";
  std::ofstream dat(work + "/study.dat");
  CRED_CHECK_ARG(dat, "cannot write " << work << "/study.dat");
  int block = 0;
  for (const StudyTaskResults& task : data.tasks) {
    if (task.measures.empty()) continue;
    for (const std::string& column : columns) {
      const auto it = std::find_if(task.measures.begin(), task.measures.end(),
                                   [&](const StudyMeasure& m) { return m.name == column; });
      if (it == task.measures.end()) {
        body << "set multiplot next\n";
        continue;
      }
      const StudyMeasure& m = *it;
      // Block 2k: x, min, q1, median, q3, max per condition with data;
      // block 2k + 1: x, value per participant, jittered apart.
      dat << "# " << task.task << ": " << m.name << "\n";
      for (size_t c = 0; c < m.values.size(); ++c) {
        const ConditionSummary s = SummariseCondition(m.values[c]);
        if (s.n > 0) {
          dat << c + 1 << ' ' << s.min << ' ' << s.q1 << ' ' << s.median << ' ' << s.q3 << ' '
              << s.max << '\n';
        }
      }
      dat << "\n\n";
      for (size_t c = 0; c < m.values.size(); ++c) {
        int i = 0;
        for (const auto& [participant, v] : m.values[c]) {
          dat << c + 1 + 0.03 * ((i++ % 7) - 3) << ' ' << v << '\n';
        }
      }
      dat << "\n\n";
      const double pad = 0.05 * (m.high - m.low);
      body << "set title " << GnuplotQuote(task.task + ": " + m.name) << "\nset ylabel "
           << GnuplotQuote(m.axis) << "\nset yrange [" << m.low - pad << ":" << m.high + pad
           << "]\nplot 'study.dat' index " << block
           << " using 1:3:2:6:5 with candlesticks whiskerbars 0.5 lc rgb '#1f77b4' lw 1.5, \\\n"
           << "     'study.dat' index " << block
           << " using 1:4:4:4:4 with candlesticks lc rgb '#d62728' lw 3, \\\n"
           << "     'study.dat' index " << block + 1
           << " using 1:2 with points pt 7 ps 0.5 lc rgb '#555555'\n";
      block += 2;
    }
  }
  dat.close();
  CRED_CHECK_ARG(dat, "cannot write " << work << "/study.dat");
  body << "unset multiplot\n";
  const std::string size =
      std::to_string(420 * columns.size()) + "," + std::to_string(80 + 360 * rows);
  {
    std::ofstream gp(work + "/study.gp");
    CRED_CHECK_ARG(gp, "cannot write " << work << "/study.gp");
    gp << "set terminal " << png_terminal << " size " << size << "\nset output 'study.png'\n"
       << body.str() << "set terminal svg size " << size << " dynamic\nset output 'study.svg'\n"
       << body.str();
  }
  const std::string command = "cd '" + work + "' && gnuplot study.gp";
  const int status = std::system(command.c_str());
  CRED_CHECK_ARG(status == 0, "gnuplot failed (exit status " << status << "): " << command
                                  << "; no picture written");
  for (const char* ext : {".png", ".svg"}) {
    const std::string from = work + "/study" + ext, to = flags.out + ext;
    CRED_CHECK_ARG(std::rename(from.c_str(), to.c_str()) == 0,
                   "cannot rename " << from << " to " << to);
  }
}

int RunStudy(const ReportFlags& flags) {
  const StudyData data = ReadStudy(flags);
  WriteFileAtomically(flags.out + ".md", StudyTables(data));
  // The summary: participants, then each measure's medians and the pairs Holm rejects.
  const int simulated = CountSimulated(data);
  std::printf("%s: %zu participants (%d simulated)%s\n", data.plan.name.c_str(),
              data.participants.size(), simulated,
              simulated > 0 ? " — simulated participants" : "");
  for (const StudyTaskResults& task : data.tasks) {
    for (const StudyMeasure& m : task.measures) {
      std::printf("  %s, %s: median", task.task.c_str(), m.name.c_str());
      for (size_t c = 0; c < m.values.size(); ++c) {
        const ConditionSummary s = SummariseCondition(m.values[c]);
        if (s.n > 0) {
          std::printf(" %s %.3f (n %d)", data.plan.conditions[c].name.c_str(), s.median, s.n);
        }
      }
      std::string significant;
      for (const PairTest& p : PairTests(m)) {
        if (p.holm <= 0.05) {
          significant += (significant.empty() ? "" : ", ") + data.plan.conditions[p.a].name +
                         " vs " + data.plan.conditions[p.b].name;
        }
      }
      std::printf("; Holm p ≤ 0.05: %s\n", significant.empty() ? "none" : significant.c_str());
    }
    for (const std::string& name : task.left_out) {
      std::printf("  %s, %s: no data\n", task.task.c_str(), name.c_str());
    }
  }
  if (!flags.plot) return 0;
  if (std::all_of(data.tasks.begin(), data.tasks.end(),
                  [](const StudyTaskResults& t) { return t.measures.empty(); })) {
    std::fprintf(stderr, "cred-report: no measure has data: no figure; tables %s.md\n",
                 flags.out.c_str());
    return 0;
  }
  const std::string png = GnuplotHasTerminal("pngcairo") ? "pngcairo" : "png truecolor";
  PlotStudy(flags, data, png);
  std::fprintf(stderr, "cred-report: %s.png, %s.svg, tables %s.md\n", flags.out.c_str(),
               flags.out.c_str(), flags.out.c_str());
  return 0;
}

}  // namespace
}  // namespace cred

int main(int argc, char** argv) {
  CLI::App app{"cred-report: figures (PNG and SVG, via gnuplot) and a table from "
               "cred-experiment's CSV: accuracy versus round, mean with a 95 % confidence band "
               "across sessions (users × seeds), one panel per experiment (baselines, ablations, domain "
               "randomisation).\n"
               "cred-report --study --db FILE [--study-id ID] -o PREFIX: a user study's analysis "
               "from its session database (read only): per task, measure (reward correlation = "
               "the accuracy of the last round with one in the condition's session, raw TLX = the "
               "mean of the six NASA-TLX scales, each "
               "Likert item) and condition the n, median and IQR; for each pair of conditions a "
               "two-sided paired Wilcoxon signed-rank test with Holm-Bonferroni correction; "
               "writes <out>.md (tables) and <out>.png, <out>.svg (box plots)"};
  cred::ReportFlags f;
  app.add_option("csv", f.csv, "cred-experiment's CSV (not with --study)");
  app.add_option("-o,--out", f.out,
                 "Output prefix: writes <out>.png, <out>.svg, <out>.md (table), and without "
                 "--study <out>.dat and <out>.gp (gnuplot data and script)")
      ->required();
  app.add_flag("--study", f.study, "Analyse a user study from --db instead of a CSV");
  app.add_option("--db", f.db, "--study: the session database holding the study");
  app.add_option("--study-id", f.study_id,
                 "--study: the study to analyse (default: the only one in --db)");
  app.add_option("--title", f.title,
                 "Figure title (default: the domain, from the session ids, e.g. \"Lunar "
                 "Lander\"; with --study the study's name)");
  app.add_option("--checkpoint", f.checkpoint, "The table's accuracy column at this round")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  bool table_only = false;
  app.add_flag("--table-only", table_only, "Only the table, no figures (no gnuplot needed)");
  try {
    app.parse(argc, argv);
    if (f.study) {
      if (f.db.empty()) throw CLI::RequiredError("--db (with --study)");
      if (!f.csv.empty()) throw CLI::ValidationError("csv", "a CSV is not read with --study");
    } else {
      if (f.csv.empty()) throw CLI::RequiredError("csv");
      if (!f.db.empty() || !f.study_id.empty()) {
        throw CLI::ValidationError("--db", "--db and --study-id need --study");
      }
    }
  } catch (const CLI::ParseError& e) {
    return cred::ParseErrorStatus(app, e);
  }
  f.plot = !table_only;
  try {
    return f.study ? cred::RunStudy(f) : cred::Run(f);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred-report: error: %s\n", e.what());
    return 2;
  }
}
