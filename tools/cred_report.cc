// cred-report: turns cred-experiment's CSV into the paper's figure layout —
// accuracy versus round, mean and 95 % confidence band across users (and
// seeds), one panel per experiment: baselines (CRED, RR, MBP), ablations
// (CRED, CR, MBP-ED), domain randomisation (CRED, RR-DR, MBP-DR, CR-DR) — as
// PNG and SVG through gnuplot, plus a Markdown table per method: final
// accuracy, rounds to reach 0.9 and 0.95, query-generation time per round,
// and, from CSVs that have the columns, the final trajectory accuracy (r over
// real trajectories) and the number of rounds whose pair had equal features.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "common/method.h"

namespace cred {
namespace {

struct ReportFlags {
  std::string csv;
  std::string out;  // output prefix
  std::string title;  // "": the domain, from the session ids
  int checkpoint = 16;
  bool plot = true;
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

}  // namespace
}  // namespace cred

int main(int argc, char** argv) {
  CLI::App app{"cred-report: figures (PNG and SVG, via gnuplot) and a table from "
               "cred-experiment's CSV: accuracy versus round, mean with a 95 % confidence band "
               "across users, one panel per experiment (baselines, ablations, domain "
               "randomisation)"};
  cred::ReportFlags f;
  app.add_option("csv", f.csv, "cred-experiment's CSV")->required();
  app.add_option("-o,--out", f.out,
                 "Output prefix: writes <out>.png, <out>.svg, <out>.md (table), <out>.dat and "
                 "<out>.gp (gnuplot data and script)")
      ->required();
  app.add_option("--title", f.title,
                 "Figure title (default: the domain, from the session ids, e.g. \"Lunar Lander\")");
  app.add_option("--checkpoint", f.checkpoint, "The table's accuracy column at this round")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  bool table_only = false;
  app.add_flag("--table-only", table_only, "Only the table, no figures (no gnuplot needed)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  f.plot = !table_only;
  try {
    return cred::Run(f);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred-report: error: %s\n", e.what());
    return 2;
  }
}
