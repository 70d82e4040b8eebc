#pragma once
// Command-line flags shared by `cred` and the service executables, so every
// process of a session names its domain, transport and session the same way.

#include <CLI/CLI.hpp>
#include <string>

#include <nlohmann/json.hpp>

#include "common/session_config.h"
#include "services/wire/transport.h"

namespace cred {

struct DomainFlags {
  std::string domain = "navigation";
  std::string map;          // navigation: .osm / .osm.bz2 / .osm.gz / .osm.pbf
  std::string start, goal;  // navigation: OSM node id or "lat,lon"
  std::string terrain_set;  // navigation: default | full
  int segments = 0;         // navigation: 0 = domain default
  std::string config_json;  // overrides all of the above when set
};
void AddDomainFlags(CLI::App& app, DomainFlags* flags);
// Throws InvalidArgument on a malformed --start/--goal or --domain-config.
nlohmann::json DomainConfigFromFlags(const DomainFlags& flags);

struct TransportFlags {
  std::string url;       // empty: the command's default
  std::string key_file;  // the session key (docs/security.md); empty: none
  bool insecure = false; // udpm beyond this host without a key, knowingly
};
void AddTransportFlags(CLI::App& app, TransportFlags* flags, const std::string& default_help);
// The transport the flags ask for: the URL (default_url when none is given)
// and the key read from --key-file. Throws InvalidArgument for a udpm URL
// with ttl > 0 (other hosts hear it) and no key, unless --insecure.
LcmTransport::Options TransportOptionsFromFlags(const TransportFlags& flags,
                                                const std::string& default_url);

// Checks a --plan-url flag (docs/pipeline.md, "Plan traffic"): "" or a
// udpm:// URL (IsPlanUrl), and, as for --lcm-url, one with ttl > 0 only with
// --key-file or --insecure. Throws InvalidArgument naming the flag.
void CheckPlanUrlFlag(const TransportFlags& flags, const std::string& plan_url);

// The LCM URL for multi-process sessions: host-only (ttl=0), so a session
// stays off the lab network unless a deployment asks for ttl=1 (docs/deploy.md).
inline constexpr char kDefaultUdpmUrl[] = "udpm://239.255.76.67:7667?ttl=0";
// Each domain's likelihood β (Domain::likelihood_beta), as the --beta help of
// `cred run` and cred-experiment states it; cli_test checks it against the
// domains, so the help cannot drift from them.
inline constexpr char kLikelihoodBetaDefaults[] = "10 on lunar-lander, 1 on navigation, 1 on tabletop";

struct SessionFlags {
  std::string method = "CRED";
  int rounds = 20;
  uint64_t seed = 0;
  std::string user = "default";  // default | user-study | kmeans:<i> | terminal | web
  double user_beta = 0.0;           // 0: noiseless
  std::string session_id;           // empty: derived from domain, method, seed and time
  int samples = 0;                  // belief samples S; 0: default
  int diverse = 0;                  // M; 0: default
  int evaluations = 0;              // environments per round; 0: default
  int bo_batch = 0;                 // BO's q; 0: the tool decides (cred run: BoBatchForWorkers)
  int bo_init = 0;                  // BO's random initial environments; 0: the tool decides
                                    // (cred run: BoInitPointsForWorkers)
  double beta = 0.0;                // the belief's likelihood β; 0: the domain's (Domain::likelihood_beta)
};
void AddSessionFlags(CLI::App& app, SessionFlags* flags);
// Checks a --method / --methods value while the flags are parsed, so the
// error names the flag and the valid methods.
CLI::Validator MethodNameValidator();
// The full session config; resolves the simulated user's w on `domain`.
SessionConfig SessionConfigFromFlags(const SessionFlags& flags, const nlohmann::json& domain_config,
                                     const Domain& domain);

}  // namespace cred
