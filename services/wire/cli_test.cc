#include "services/wire/cli.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>

#include "common/check.h"
#include "domains/registry.h"

namespace cred {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const DomainFlags& flags) {
  try {
    DomainConfigFromFlags(flags);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

TEST(DomainConfigFromFlags, NavigationFlagsBecomeTheRegistrysKeys) {
  DomainFlags flags;
  flags.start = "429454715";
  flags.goal = "37.81,-122.29";
  flags.segments = 4;
  const nlohmann::json config = DomainConfigFromFlags(flags);
  EXPECT_EQ(config.at("name"), "navigation");
  EXPECT_EQ(config.at("start"), 429454715);
  EXPECT_EQ(config.at("goal"), nlohmann::json({37.81, -122.29}));
  EXPECT_EQ(config.at("segments"), 4);
}

TEST(DomainConfigFromFlags, DomainConfigOverridesTheFlags) {
  DomainFlags flags;
  flags.config_json = R"({"name": "navigation", "length_unit_m": 2281.1})";
  const nlohmann::json config = DomainConfigFromFlags(flags);
  EXPECT_EQ(config.at("length_unit_m"), 2281.1);
}

// A config that names no domain, or is not JSON, is refused with the flag's
// name, not with a JSON library's type error.
TEST(DomainConfigFromFlags, RejectsAConfigWithoutAStringName) {
  DomainFlags flags;
  for (const char* bad : {R"({"domain": "navigation", "horizon": 8})", R"({"name": 3})", "[1, 2]",
                          R"("navigation")"}) {
    flags.config_json = bad;
    const std::string error = ErrorOf(flags);
    EXPECT_THAT(error, HasSubstr("--domain-config must be a JSON object with a string \"name\"")) << bad;
    EXPECT_THAT(error, HasSubstr("navigation, lunar-lander, tabletop")) << bad;
  }
  flags.config_json = "{name: navigation}";
  EXPECT_THAT(ErrorOf(flags), HasSubstr("--domain-config is not valid JSON"));
}

TEST(DomainConfigFromFlags, RejectsNavigationFlagsForOtherDomains) {
  DomainFlags flags;
  flags.domain = "lunar-lander";
  flags.map = "map.osm";
  EXPECT_THAT(ErrorOf(flags), HasSubstr("are navigation flags"));
  flags.map.clear();
  flags.start = "not-a-node";
  EXPECT_THAT(ErrorOf(flags), HasSubstr("navigation flags"));
  flags.domain = "navigation";
  EXPECT_THAT(ErrorOf(flags), HasSubstr("--start must be an OSM node id or \"lat,lon\""));
}

// The rule cred run and cred-planner-worker apply to --plan-url.
TEST(CheckPlanUrlFlag, TakesUdpmOnlyAndTtlAboveZeroOnlyWithAKey) {
  TransportFlags flags;
  EXPECT_NO_THROW(CheckPlanUrlFlag(flags, ""));
  EXPECT_NO_THROW(CheckPlanUrlFlag(flags, "udpm://239.255.76.67:7700?ttl=0"));
  EXPECT_THROW(CheckPlanUrlFlag(flags, "memq://"), InvalidArgument);
  EXPECT_THROW(CheckPlanUrlFlag(flags, "udpm://239.255.76.67:7700?ttl=1"), InvalidArgument);
  flags.insecure = true;
  EXPECT_NO_THROW(CheckPlanUrlFlag(flags, "udpm://239.255.76.67:7700?ttl=1"));
  flags.insecure = false;
  flags.key_file = "session.key";  // not read: only --lcm-url's key is
  EXPECT_NO_THROW(CheckPlanUrlFlag(flags, "udpm://239.255.76.67:7700?ttl=1"));
}

}  // namespace
}  // namespace cred

namespace cred {
namespace {

// Two sessions started with the same flags in the same second (or the same
// microsecond on two hosts) get distinct ids.
TEST(SessionConfigFromFlags, DefaultSessionIdsAreUnique) {
  const nlohmann::json config = {{"name", "navigation"}};
  const auto domain = MakeDomain(config);
  SessionFlags flags;
  std::set<std::string> ids;
  for (int i = 0; i < 50; ++i) ids.insert(SessionConfigFromFlags(flags, config, *domain).session_id);
  EXPECT_EQ(ids.size(), 50u);
  EXPECT_THAT(*ids.begin(), ::testing::MatchesRegex(
                                "navigation-CRED-s0-[0-9]{8}T[0-9]{6}\\.[0-9]{6}Z-[0-9a-f]{4}"));
  flags.session_id = "given";
  EXPECT_EQ(SessionConfigFromFlags(flags, config, *domain).session_id, "given");
}

// Without --beta the belief and the information gain take the domain's
// likelihood β (Lunar Lander's features are the coarser); --beta overrides it.
TEST(SessionConfigFromFlags, TheLikelihoodBetaIsTheDomainsUnlessGiven) {
  for (const auto& [name, beta] : std::vector<std::pair<std::string, double>>{
           {"navigation", 1.0}, {"lunar-lander", 10.0}}) {
    SCOPED_TRACE(name);
    const nlohmann::json config = {{"name", name}};
    const auto domain = MakeDomain(config);
    EXPECT_EQ(domain->likelihood_beta(), beta);
    SessionFlags flags;
    SessionConfig c = SessionConfigFromFlags(flags, config, *domain);
    EXPECT_EQ(c.belief.beta, beta);
    EXPECT_EQ(c.generator.beta, beta);
    // Stored in the session config, so a later default cannot change a replay.
    EXPECT_EQ(SessionConfig::FromJson(c.ToJson()).belief.beta, beta);
    flags.beta = 0.5;
    c = SessionConfigFromFlags(flags, config, *domain);
    EXPECT_EQ(c.belief.beta, 0.5);
    EXPECT_EQ(c.generator.beta, 0.5);
  }
}

// --bo-batch and --bo-init reach the generator's options and its stored
// config, capped at the environments evaluated; 0 leaves the defaults for the
// tool to decide (cred run: BoBatchForWorkers, BoInitPointsForWorkers).
TEST(SessionConfigFromFlags, BoBatchAndInitPointsAreStoredInTheConfig) {
  const nlohmann::json config = {{"name", "navigation"}};
  const auto domain = MakeDomain(config);
  SessionFlags flags;
  SessionConfig c = SessionConfigFromFlags(flags, config, *domain);
  EXPECT_EQ(c.generator.bo_batch, 1);
  EXPECT_EQ(c.generator.bayesian_optimization.init_points, 5);
  flags.bo_batch = 16;
  flags.bo_init = 6;
  c = SessionConfigFromFlags(flags, config, *domain);
  EXPECT_EQ(c.generator.bo_batch, 16);
  EXPECT_EQ(c.generator.bayesian_optimization.init_points, 6);
  const SessionConfig stored = SessionConfig::FromJson(c.ToJson());
  EXPECT_EQ(stored.generator.bo_batch, 16);
  EXPECT_EQ(stored.generator.bayesian_optimization.init_points, 6);
  flags.evaluations = 4;
  flags.bo_init = 9;
  c = SessionConfigFromFlags(flags, config, *domain);
  EXPECT_EQ(c.generator.bayesian_optimization.init_points, 4);
}

// The --beta help of `cred run` and cred-experiment names every domain's β.
TEST(SessionFlags, TheBetaHelpStatesEachDomainsLikelihoodBeta) {
  const std::string help = kLikelihoodBetaDefaults;
  for (const std::string name : {"navigation", "lunar-lander", "tabletop"}) {
    const auto domain = MakeDomain(nlohmann::json{{"name", name}});
    std::ostringstream stated;
    stated << domain->likelihood_beta() << " on " << name;
    EXPECT_THAT(help, HasSubstr(stated.str()));
  }
  CLI::App app;
  SessionFlags flags;
  AddSessionFlags(app, &flags);
  EXPECT_THAT(app.help(), HasSubstr(help));
}

}  // namespace
}  // namespace cred
