#include "services/wire/cli.h"

#include <cstdio>
#include <cstdlib>
#include <random>

#include <chrono>
#include <ctime>

#include "common/check.h"
#include "common/domain.h"
#include "common/method.h"
#include "domains/registry.h"
#include "services/wire/messages.h"
#include "services/wire/transport_pool.h"

namespace cred {
namespace {

nlohmann::json ParseNode(const std::string& text, const char* flag) {
  const auto comma = text.find(',');
  try {
    if (comma == std::string::npos) {
      size_t used = 0;
      const long long id = std::stoll(text, &used);
      if (used == text.size()) return id;
    } else {
      size_t used_lat = 0, used_lon = 0;
      const double lat = std::stod(text.substr(0, comma), &used_lat);
      const double lon = std::stod(text.substr(comma + 1), &used_lon);
      if (used_lat == comma && used_lon == text.size() - comma - 1) return {lat, lon};
    }
  } catch (const std::exception&) {
  }
  CRED_CHECK_ARG(false, flag << " must be an OSM node id or \"lat,lon\", got \"" << text << "\"");
  return {};
}

std::string DomainNamesText() {
  std::string names;
  for (const auto& n : DomainNames()) names += (names.empty() ? "" : ", ") + n;
  return names;
}

}  // namespace

void AddDomainFlags(CLI::App& app, DomainFlags* f) {
  app.add_option("--domain", f->domain, "Domain: " + DomainNamesText())->capture_default_str();
  app.add_option("--map", f->map, "navigation: OSM map (.osm, .osm.bz2, .osm.gz, .osm.pbf); "
                                  "default: West-Oakland.osm.bz2 from python-osmnx-doc");
  app.add_option("--start", f->start, "navigation: start, OSM node id or lat,lon");
  app.add_option("--goal", f->goal, "navigation: goal, OSM node id or lat,lon");
  app.add_option("--terrain-set", f->terrain_set,
                 "navigation: terrain types, 'default' (paved, grass, asphalt, concrete as "
                 "features; brick on the map, its distance implied by the length) or 'full' "
                 "(brick a feature too)");
  app.add_option("--segments", f->segments,
                 "navigation: stretches of the shortest path that θ re-surfaces (default 6)");
  app.add_option("--domain-config", f->config_json,
                 "The domain as JSON (domains/registry.h); overrides the domain flags");
}

nlohmann::json DomainConfigFromFlags(const DomainFlags& f) {
  if (!f.config_json.empty()) {
    nlohmann::json config;
    try {
      config = nlohmann::json::parse(f.config_json);
    } catch (const nlohmann::json::exception& e) {
      CRED_CHECK_ARG(false, "--domain-config is not valid JSON: " << e.what());
    }
    CRED_CHECK_ARG(config.is_object() && config.contains("name") && config["name"].is_string(),
                   "--domain-config must be a JSON object with a string \"name\" (the domain: "
                       << DomainNamesText() << "), got " << config.dump());
    return config;
  }
  nlohmann::json config = {{"name", f.domain}};
  if (f.domain == "navigation") {
    if (!f.map.empty()) config["map"] = f.map;
    if (!f.start.empty()) config["start"] = ParseNode(f.start, "--start");
    if (!f.goal.empty()) config["goal"] = ParseNode(f.goal, "--goal");
    if (!f.terrain_set.empty()) config["terrain_set"] = f.terrain_set;
    if (f.segments > 0) config["segments"] = f.segments;
  } else {
    CRED_CHECK_ARG(f.map.empty() && f.start.empty() && f.goal.empty() && f.terrain_set.empty() &&
                       f.segments == 0,
                   "--map, --start, --goal, --terrain-set and --segments are navigation flags");
  }
  return config;
}

void AddTransportFlags(CLI::App& app, TransportFlags* f, const std::string& default_help) {
  app.add_option("--lcm-url", f->url, "LCM provider URL (" + default_help + ")");
  app.add_option("--key-file", f->key_file,
                 "The session key (32 bytes, mode 0600; deploy/launch.sh makes one): every "
                 "message is signed with it and only messages signed with it are heard "
                 "(docs/security.md)");
  app.add_flag("--insecure", f->insecure,
               "Allow a udpm URL with ttl > 0 (heard by other hosts) without --key-file");
}

namespace {
// A udpm URL with ttl > 0 is heard by other hosts: without a key, only with --insecure.
void CheckTtlNeedsKey(const TransportFlags& f, const std::string& url) {
  int ttl = 0;  // LCM's default
  const auto at = url.find("ttl=");
  if (at != std::string::npos) ttl = std::atoi(url.c_str() + at + 4);
  CRED_CHECK_ARG(url.rfind("udpm://", 0) != 0 || ttl == 0 || f.insecure,
                 url << " has ttl=" << ttl
                     << ": other hosts hear the session and anyone there could speak "
                        "in it; give the session key with --key-file (or --insecure "
                        "to run without one)");
}
}  // namespace

LcmTransport::Options TransportOptionsFromFlags(const TransportFlags& f,
                                                const std::string& default_url) {
  LcmTransport::Options options;
  options.url = f.url.empty() ? default_url : f.url;
  if (!f.key_file.empty()) {
    options.key = MessageAuthenticator::ReadKeyFile(f.key_file);
    return options;
  }
  CheckTtlNeedsKey(f, options.url);
  return options;
}

void CheckPlanUrlFlag(const TransportFlags& f, const std::string& plan_url) {
  CRED_CHECK_ARG(IsPlanUrl(plan_url), "--plan-url '" << plan_url << "' is not a udpm:// URL");
  if (f.key_file.empty()) CheckTtlNeedsKey(f, plan_url);
}

CLI::Validator MethodNameValidator() {
  return CLI::Validator(
      [](std::string& name) -> std::string {
        return FindMethod(name) ? ""
                                : "unknown method '" + name + "' (valid: " + MethodNames() + ")";
      },
      "METHOD");
}

void AddSessionFlags(CLI::App& app, SessionFlags* f) {
  app.add_option("--method", f->method,
                 "Query method: " + MethodNames())
      ->capture_default_str()
      ->check(MethodNameValidator());
  app.add_option("--rounds", f->rounds, "Query rounds")->capture_default_str()->check(
      CLI::Range(1, 10000));
  app.add_option("--seed", f->seed, "Session seed (the whole session is reproducible from it)")
      ->capture_default_str();
  app.add_option("--user", f->user,
                 "Who answers: default (user-study where the domain has one, else kmeans:0), "
                 "user-study (simulated, the paper's user-study ground truth), "
                 "kmeans:<0..9> (simulated, one of the 10 K-means ground truths), terminal "
                 "(you, at this terminal) or web (a person at the web collector's page: see "
                 "--web-port)")
      ->capture_default_str();
  app.add_option("--user-beta", f->user_beta,
                 "Simulated user's rationality β: 0 answers noiselessly, β > 0 Boltzmann")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--session-id", f->session_id,
                 "Session id (default: <domain>-<method>-s<seed>-<UTC time to the microsecond>-"
                 "<random hex>, unique)");
  app.add_option("--samples", f->samples, "Belief samples S (default 1000)")
      ->check(CLI::Range(2, 20000));
  app.add_option("--diverse", f->diverse, "Diverse weights M planned per environment (default 10)")
      ->check(CLI::Range(2, 512));
  app.add_option("--beta", f->beta,
                 "Rationality β of the Boltzmann likelihood the belief and the information gain "
                 "assume (default: the domain's, Domain::likelihood_beta: " +
                     std::string(kLikelihoodBetaDefaults) + ")")
      ->check(CLI::PositiveNumber);
  app.add_option("--evaluations", f->evaluations,
                 "Environments evaluated per round by BO / randomisation (default 30)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--bo-batch", f->bo_batch,
                 "Environments Bayesian optimisation proposes and plans together per step after "
                 "its random ones (--bo-init; kriging believer); 1 is the paper's sequential BO. "
                 "0 (default): cred run (and cred study, unless its plan sets bo_batch) takes the "
                 "smallest q >= 8 and >= the workers (up to 16) whose q x M plans share evenly "
                 "among their workers, at most 16 (8 for 1, 2, 4 or 8 workers, 9 for 3, 16 for 16 "
                 "and 32); cred-experiment takes 1. The session config stores the q used")
      ->check(CLI::Range(0, 1000));
  app.add_option("--bo-init", f->bo_init,
                 "Random environments Bayesian optimisation evaluates first, as one batch, before "
                 "the GP guides. 0 (default): cred run (and cred study, unless its plan sets "
                 "bo_init_points) takes 5, or as many as fit in the plan steps 5 need on their "
                 "workers (the extra ones plan on workers that would wait; 6 for 12, 15, 16 and "
                 "32 workers with M = 10); cred-experiment takes 5. The session config stores the "
                 "number used")
      ->check(CLI::Range(0, 1000));
}

SessionConfig SessionConfigFromFlags(const SessionFlags& f, const nlohmann::json& domain_config,
                                     const Domain& domain) {
  SessionConfig c;
  c.domain = domain_config;
  c.rounds = f.rounds;
  c.seed = f.seed;
  c.generator.method = ParseMethod(f.method);
  c.generator.seed = f.seed;
  if (f.diverse > 0) {
    c.generator.num_diverse_weights = f.diverse;
    c.generator.num_candidate_weights = std::max(c.generator.num_candidate_weights, f.diverse);
  }
  if (f.evaluations > 0) c.generator.environment_evaluations = f.evaluations;
  if (f.bo_batch > 0) c.generator.bo_batch = std::min(f.bo_batch, c.generator.environment_evaluations);
  if (f.bo_init > 0) {
    c.generator.bayesian_optimization.init_points =
        std::min(f.bo_init, c.generator.environment_evaluations);
  }
  if (f.samples > 0) c.belief.num_samples = f.samples;
  c.belief.beta = f.beta > 0 ? f.beta : domain.likelihood_beta();
  c.generator.beta = c.belief.beta;
  if (f.user == "terminal" || f.user == "web") {
    c.user.kind = f.user == "web" ? UserConfig::Kind::kWeb : UserConfig::Kind::kTerminal;
    c.user.preset = f.user;
  } else {
    c.user.preset = f.user;
    c.user.beta = f.user_beta;
    c.user.seed = f.seed;
  }
  ResolveUserWeights(domain, &c.user);
  if (f.session_id.empty()) {
    // Microseconds and a random part: two sessions started in the same
    // second (or microsecond, on two hosts) still get distinct ids.
    const int64_t utime = NowUtime();
    const std::time_t now = static_cast<std::time_t>(utime / 1000000);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%S", std::gmtime(&now));
    std::random_device device;
    char suffix[40];
    std::snprintf(suffix, sizeof suffix, ".%06lldZ-%04x", static_cast<long long>(utime % 1000000),
                  static_cast<unsigned>(device() & 0xffff));
    c.session_id = domain.name() + "-" + MethodName(c.generator.method) + "-s" +
                   std::to_string(f.seed) + "-" + stamp + suffix;
  } else {
    c.session_id = f.session_id;
  }
  c.Validate();
  return c;
}

}  // namespace cred
