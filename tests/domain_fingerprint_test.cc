// DomainFingerprint on the real domains: the processes of a session compare
// it to tell a worker loaded with another map, model or option from one that
// loaded the same domain (docs/protocol.md).

#include "common/domain_fingerprint.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "domains/registry.h"

namespace cred {
namespace {

// Memoised by the config's text: a Lunar Lander fingerprint costs a second
// of plans (its feature ranges), and several checks share one.
std::string Of(const nlohmann::json& config) {
  static std::map<std::string, std::string> memo;
  auto [it, inserted] = memo.try_emplace(config.dump());
  if (inserted) it->second = DomainFingerprint(*MakeDomain(config));
  return it->second;
}

TEST(DomainFingerprintTest, SameDomainSameFingerprintHoweverSpelled) {
  const std::string plain = Of({{"name", "navigation"}});
  EXPECT_EQ(plain.size(), 16u);
  EXPECT_EQ(plain, Of({{"name", "navigation"}}));  // deterministic, across builds of the domain
  EXPECT_EQ(plain, Of(DefaultDomainConfig("navigation")));  // defaults spelled out
}

TEST(DomainFingerprintTest, AnotherMapOrOptionChangesIt) {
  const std::string plain = Of({{"name", "navigation"}});
  EXPECT_NE(plain, Of({{"name", "navigation"}, {"segments", 4}}));
  EXPECT_NE(plain, Of({{"name", "navigation"}, {"terrain_seed", 2}}));
  EXPECT_NE(plain, Of({{"name", "navigation"}, {"length_unit_m", 25.0}}));
  EXPECT_NE(plain, Of({{"name", "lunar-lander"}}));
  EXPECT_NE(Of({{"name", "lunar-lander"}}), Of({{"name", "lunar-lander"}, {"seed", 1}}));
}

// The planner's search model is part of the domain: the search model of the
// experiments before 24 December (12/4 Box2D iterations, CEM 4 iterations)
// plans other landings than the default, and the defaults spelled out give
// the default's.
TEST(DomainFingerprintTest, TheLunarLanderSearchModelIsPartOfIt) {
  const std::string plain = Of({{"name", "lunar-lander"}});
  EXPECT_EQ(plain, Of(DefaultDomainConfig("lunar-lander")));
  EXPECT_NE(plain, Of({{"name", "lunar-lander"},
                       {"cem_iterations", 4},
                       {"search_velocity_iterations", 12},
                       {"search_position_iterations", 4}}));
  EXPECT_THROW(MakeDomain({{"name", "lunar-lander"}, {"search_velocity_iterations", 0}}), std::invalid_argument);
  EXPECT_THROW(MakeDomain({{"name", "lunar-lander"}, {"search_position_iterations", "4"}}), std::invalid_argument);
  EXPECT_THROW(MakeDomain({{"name", "lunar-lander"}, {"search_velocity_iterations", 5000}}), std::invalid_argument);
}

}  // namespace
}  // namespace cred
