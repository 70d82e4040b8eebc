// DomainFingerprint on the real domains: the processes of a session compare
// it to tell a worker loaded with another map, model or option from one that
// loaded the same domain (docs/protocol.md).

#include "common/domain_fingerprint.h"

#include <gtest/gtest.h>

#include "domains/registry.h"

namespace cred {
namespace {

std::string Of(const nlohmann::json& config) { return DomainFingerprint(*MakeDomain(config)); }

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

}  // namespace
}  // namespace cred
