#include "common/method.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/check.h"

namespace cred {
namespace {

using ::testing::HasSubstr;

TEST(FindMethod, FindsEveryMethodByItsNameInAnyCaseAndWithUnderscores) {
  for (Method m : AllMethods()) {
    EXPECT_EQ(FindMethod(MethodName(m)), m);
    EXPECT_EQ(ParseMethod(MethodName(m)), m);
  }
  EXPECT_EQ(FindMethod("cr_dr"), Method::kCrDr);
  EXPECT_EQ(FindMethod("Mbp-Ed"), Method::kMbpEd);
  EXPECT_EQ(FindMethod("CRD"), std::nullopt);
  EXPECT_EQ(FindMethod(""), std::nullopt);
}

TEST(ParseMethod, AnUnknownNameIsRefusedListingTheValidOnes) {
  EXPECT_EQ(MethodNames(), "CRED, CR, CR-DR, RR, RR-DR, MBP, MBP-ED, MBP-DR");
  try {
    ParseMethod("NOPE");
    FAIL() << "NOPE was parsed";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown method 'NOPE' (valid: " + MethodNames() + ")"));
  }
}

}  // namespace
}  // namespace cred
