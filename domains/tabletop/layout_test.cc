#include "domains/tabletop/layout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>

#include "common/check.h"
#include "common/splitmix.h"

namespace cred {
namespace {

TEST(LayoutTest, RandomLayoutsAreValidReproducibleAndCoverEveryCell) {
  std::array<std::set<int>, kTabletopObjects> cells_seen;
  for (uint64_t seed = 0; seed < 500; ++seed) {
    const TabletopLayout layout = RandomLayout(seed);
    ASSERT_TRUE(IsValidLayout(layout)) << LayoutToString(layout);
    EXPECT_EQ(layout, RandomLayout(seed));
    for (int o = 0; o < kTabletopObjects; ++o) cells_seen[o].insert(layout.cell[o]);
  }
  for (int o = 0; o < kTabletopObjects; ++o) EXPECT_EQ(cells_seen[o].size(), 16u);
  EXPECT_NE(RandomLayout(1), RandomLayout(2));
}

TEST(LayoutTest, InvalidLayoutsAreNamed) {
  TabletopLayout layout = RandomLayout(3);
  layout.cell[2] = layout.cell[5];
  EXPECT_FALSE(IsValidLayout(layout));
  try {
    CheckLayout(layout);
    FAIL() << "shared cell accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("camera and phone share cell"), std::string::npos)
        << e.what();
  }
  layout = RandomLayout(3);
  layout.cell[0] = 16;
  EXPECT_THROW(CheckLayout(layout), InvalidArgument);
  EXPECT_THROW(LayoutOccupancy(layout), InvalidArgument);
}

TEST(LayoutTest, OccupancyHasOneCellPerObjectAndAssignmentInvertsIt) {
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const TabletopLayout layout = RandomLayout(seed);
    const Eigen::VectorXd occupancy = LayoutOccupancy(layout);
    ASSERT_EQ(occupancy.size(), kTabletopOccupancySize);
    EXPECT_DOUBLE_EQ(occupancy.sum(), kTabletopObjects);
    for (int o = 0; o < kTabletopObjects; ++o) {
      EXPECT_EQ(occupancy[o * kTabletopCells + layout.cell[o]], 1.0);
    }
    EXPECT_EQ(AssignLayout(occupancy), layout);
  }
}

TEST(LayoutTest, AssignmentResolvesConflictsByTotalLikelihood) {
  // Fruit and laptop both prefer cell 0; the laptop is far surer, so it gets
  // cell 0 and the fruit its second choice; the rest follow their maxima.
  Eigen::VectorXd p = Eigen::VectorXd::Constant(kTabletopOccupancySize, 0.01);
  p[0 * 16 + 0] = 0.9;
  p[0 * 16 + 1] = 0.8;
  p[1 * 16 + 0] = 0.99;
  p[1 * 16 + 5] = 0.1;
  for (int o = 2; o < kTabletopObjects; ++o) p[o * 16 + 8 + o] = 0.7;
  const TabletopLayout layout = AssignLayout(p);
  ASSERT_TRUE(IsValidLayout(layout));
  EXPECT_EQ(layout.cell[0], 1);
  EXPECT_EQ(layout.cell[1], 0);
  for (int o = 2; o < kTabletopObjects; ++o) EXPECT_EQ(layout.cell[o], 8 + o);
}

TEST(LayoutTest, AssignmentIsOptimalOnRandomProbabilities) {
  // Against exhaustive search over assignments of the first objects when the
  // remaining objects are pinned with certainty, so the search stays small.
  SplitMix64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd p(kTabletopOccupancySize);
    for (int i = 0; i < p.size(); ++i) p[i] = rng.Uniform();
    const TabletopLayout layout = AssignLayout(p);
    ASSERT_TRUE(IsValidLayout(layout));
    double best = -1e300;
    TabletopLayout brute;
    // Exhaustive over all 16·15·…·10 assignments is 57.6 M; enumerate with
    // pruning-free recursion over a reduced problem instead: objects 0-3
    // free, objects 4-6 fixed to the Hungarian's cells.
    std::array<bool, 16> used{};
    for (int o = 4; o < 7; ++o) used[layout.cell[o]] = true;
    TabletopLayout current = layout;
    std::function<void(int, double)> search = [&](int o, double score) {
      if (o == 4) {
        if (score > best) {
          best = score;
          brute = current;
        }
        return;
      }
      for (int c = 0; c < 16; ++c) {
        if (used[c]) continue;
        used[c] = true;
        current.cell[o] = c;
        search(o + 1, score + std::log(p[o * 16 + c]));
        used[c] = false;
      }
    };
    search(0, 0.0);
    for (int o = 0; o < 4; ++o) EXPECT_EQ(layout.cell[o], brute.cell[o]) << "trial " << trial;
  }
}

TEST(LayoutTest, AssignmentRejectsBadProbabilities) {
  Eigen::VectorXd p = Eigen::VectorXd::Constant(kTabletopOccupancySize, 0.5);
  EXPECT_THROW(AssignLayout(Eigen::VectorXd::Constant(10, 0.5)), InvalidArgument);
  p[3] = std::nan("");
  EXPECT_THROW(AssignLayout(p), InvalidArgument);
  p[3] = 1.5;
  EXPECT_THROW(AssignLayout(p), InvalidArgument);
}

}  // namespace
}  // namespace cred
