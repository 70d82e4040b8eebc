#include "common/planning_backend.h"

#include <gtest/gtest.h>

#include <map>
#include <numeric>

#include "common/check.h"

namespace cred {
namespace {

PlanJob OptimalJob(int rows, double tag) {
  PlanJob job;
  job.kind = PlanJob::Kind::kOptimal;
  job.theta = Eigen::VectorXd::Constant(2, tag);
  job.weights.resize(rows, 3);
  for (int r = 0; r < rows; ++r) job.weights.row(r).setConstant(tag * 1000 + r);
  job.seed = static_cast<uint64_t>(tag) * 17;
  return job;
}

// Trajectories per slot of a split.
std::map<int, int> SlotSizes(const std::vector<PlanSlice>& slices) {
  std::map<int, int> sizes;
  for (const PlanSlice& s : slices) {
    sizes[s.slot] += PlanJobSize(s.piece);
  }
  return sizes;
}

TEST(SplitPlanJobsEvenlyTest, TwentyPlansOnSixteenWorkersTakeTwoPlanTimesAtMost) {
  // Two BO environments of M = 10 plans on 16 workers: no worker gets more
  // than ceil(20 / 16) = 2, and every worker gets one at least.
  const std::vector<PlanJob> jobs = {OptimalJob(10, 1), OptimalJob(10, 2)};
  const std::map<int, int> sizes = SlotSizes(SplitPlanJobsEvenly(jobs, 16));
  ASSERT_EQ(sizes.size(), 16u);
  for (const auto& [slot, n] : sizes) {
    EXPECT_GE(n, 1) << "slot " << slot;
    EXPECT_LE(n, 2) << "slot " << slot;
  }
}

TEST(SplitPlanJobsEvenlyTest, FiveJobsOnSixteenWorkersAreBalanced) {
  // The initial design: 5 × 10 plans. Whole-job pieces of 3, 3, 2, 2 dealt
  // round-robin left four workers with 6 plans; an even split gives 3 or 4.
  std::vector<PlanJob> jobs;
  for (int j = 0; j < 5; ++j) jobs.push_back(OptimalJob(10, j + 1));
  const std::map<int, int> sizes = SlotSizes(SplitPlanJobsEvenly(jobs, 16));
  int total = 0;
  for (const auto& [slot, n] : sizes) {
    EXPECT_TRUE(n == 3 || n == 4) << "slot " << slot << " has " << n;
    total += n;
  }
  EXPECT_EQ(total, 50);
}

TEST(SplitPlanJobsEvenlyTest, SlicesConcatenateBackToEachJobWithItsSeeds) {
  std::vector<PlanJob> jobs = {OptimalJob(7, 1), OptimalJob(3, 2), OptimalJob(9, 3)};
  PlanJob rollouts;
  rollouts.kind = PlanJob::Kind::kRandomRollouts;
  rollouts.theta = Eigen::VectorXd::Zero(2);
  rollouts.count = 11;
  rollouts.seed = 99;
  jobs.push_back(rollouts);
  for (int slots : {1, 2, 3, 5, 8, 40}) {
    const std::vector<PlanSlice> slices = SplitPlanJobsEvenly(jobs, slots);
    std::vector<int> next_row(jobs.size(), 0);
    size_t last_job = 0;
    int last_slot = 0;
    for (const PlanSlice& s : slices) {
      ASSERT_GE(s.job, last_job) << "slices out of job order, " << slots << " slots";
      ASSERT_GE(s.slot, last_slot);
      ASSERT_LT(s.slot, slots);
      last_job = s.job;
      last_slot = s.slot;
      const PlanJob& whole = jobs[s.job];
      const int begin = next_row[s.job];
      EXPECT_EQ(s.piece.seed, whole.seed + kRolloutSeedStride * static_cast<uint64_t>(begin));
      EXPECT_EQ(s.piece.theta, whole.theta);
      if (whole.kind == PlanJob::Kind::kRandomRollouts) {
        next_row[s.job] += s.piece.count;
      } else {
        const int n = static_cast<int>(s.piece.weights.rows());
        EXPECT_EQ(s.piece.weights, whole.weights.middleRows(begin, n));
        next_row[s.job] += n;
      }
    }
    EXPECT_EQ(next_row, (std::vector<int>{7, 3, 9, 11})) << slots << " slots";
    const std::map<int, int> sizes = SlotSizes(slices);
    int lo = 1 << 30, hi = 0;
    for (const auto& [slot, n] : sizes) {
      lo = std::min(lo, n);
      hi = std::max(hi, n);
    }
    EXPECT_LE(hi - lo, 1) << slots << " slots";
    EXPECT_EQ(hi, (30 + slots - 1) / slots) << slots << " slots";
  }
}

TEST(SplitPlanJobsEvenlyTest, EmptyJobsKeepTheirPlaceAndBadSlotsAreRefused) {
  const std::vector<PlanJob> jobs = {OptimalJob(0, 1), OptimalJob(2, 2)};
  const std::vector<PlanSlice> slices = SplitPlanJobsEvenly(jobs, 4);
  ASSERT_EQ(slices.size(), 3u);
  EXPECT_EQ(slices[0].job, 0u);
  EXPECT_EQ(slices[0].piece.weights.rows(), 0);
  EXPECT_THROW(SplitPlanJobsEvenly(jobs, 0), InvalidArgument);
  EXPECT_THROW(SlicePlanJob(jobs[1], 1, 2), InvalidArgument);
}

}  // namespace
}  // namespace cred
