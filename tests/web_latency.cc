// cred-web-latency: what a participant waits for on the web collector's
// page, measured in headless Chromium (tests/browser.h): from the click that
// answers a round to the next round's pictures on the screen (the page's own
// performance.now() stamps), the page's load time, and the size of its
// drawings. Answers at once, so every round's full computation is waited for.
//
//   cred-web-latency [--domains navigation,tabletop,lunar-lander] [--rounds 6]

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <thread>
#include <vector>

#include "tests/browser.h"

namespace {

using cred::testing::Browser;
using cred::testing::ChildProcess;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

int Measure(const std::string& cred, const std::string& domain, int rounds, int workers) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("cred_latency_" + domain);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ChildProcess run({cred, "run", "--domain", domain, "--user", "web", "--web-port", "0", "--rounds",
                    std::to_string(rounds), "--workers", std::to_string(workers), "--db",
                    (dir / "session.db").string(), "--quiet"},
                   (dir / "cred.log").string());
  std::string url;
  const std::regex address("answers at (http://127\\.0\\.0\\.1:[0-9]+/)");
  for (int i = 0; i < 600 && url.empty(); ++i) {
    std::smatch m;
    const std::string out = run.Output();
    if (std::regex_search(out, m, address)) url = m[1];
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (url.empty()) {
    std::fprintf(stderr, "cred-web-latency: %s: no page address:\n%s\n", domain.c_str(),
                 run.Output().c_str());
    return 1;
  }
  std::string why;
  auto browser = Browser::Start(&why);
  if (!browser) {
    std::fprintf(stderr, "cred-web-latency: %s\n", why.c_str());
    return 1;
  }
  browser->Go(url);
  double drawing_bytes = 0;
  for (int k = 1; k <= rounds; ++k) {
    if (!browser->WaitFor("document.querySelector('#query').dataset.round === '" + std::to_string(k) +
                              "' && !document.querySelector('#choose-a').disabled",
                          600000)) {
      std::fprintf(stderr, "cred-web-latency: %s: round %d never appeared\n", domain.c_str(), k);
      return 1;
    }
    drawing_bytes = std::max(
        drawing_bytes, browser->Run("return document.querySelector('#drawing-a').innerHTML.length + "
                                    "document.querySelector('#drawing-b').innerHTML.length;")
                           .get<double>());
    browser->Click(k % 2 ? "#choose-a" : "#choose-b");
  }
  browser->WaitFor("document.body.dataset.ended === '1'", 60000);
  const nlohmann::json timings = browser->Run("return window.credTimings;");
  const double load_ms =
      browser->Run("const n = performance.getEntriesByType('navigation')[0]; return n.loadEventEnd - n.startTime;")
          .get<double>();
  std::vector<double> latency;
  for (const auto& t : timings) {
    if (t.contains("next_shown")) latency.push_back(t["next_shown"].get<double>() - t["clicked"].get<double>());
  }
  run.Wait(30000);
  std::printf("%-13s %6d %7zu %10.0f %10.0f %10.0f %9.0f %9.0f\n", domain.c_str(), workers,
              latency.size(), Median(latency),
              latency.empty() ? 0.0 : *std::max_element(latency.begin(), latency.end()),
              latency.empty() ? 0.0 : *std::min_element(latency.begin(), latency.end()), load_ms,
              drawing_bytes / 1024);
  std::fflush(stdout);
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cred-web-latency: the web collector's answer-to-next-query latency, page load time "
               "and drawing size, measured in headless Chromium"};
  std::vector<std::string> domains = {"navigation", "tabletop", "lunar-lander"};
  int rounds = 6, workers = 2;
  std::string cred = std::string(CRED_BINARY_DIR) + "/tools/cred";
  app.add_option("--domains", domains, "domains to measure")->delimiter(',')->capture_default_str();
  app.add_option("--rounds", rounds, "rounds per session")->check(CLI::Range(2, 100))->capture_default_str();
  app.add_option("--workers", workers, "planner workers of cred run")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--cred", cred, "the cred executable")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::printf("%-13s %6s %7s %10s %10s %10s %9s %9s\n", "domain", "workers", "answers", "median ms",
              "max ms", "min ms", "load ms", "draw KB");
  int status = 0;
  for (const std::string& d : domains) status |= Measure(cred, d, rounds, workers);
  return status;
}
