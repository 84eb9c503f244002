#include "server/call_limits.h"

#include <gtest/gtest.h>

namespace binpick::server {
namespace {

TEST(CallLimits, RefusesAPlanPicksOverTheCellsLimitAndFreesTheSlotWhenDone) {
  CallLimitsOptions options;
  options.max_plan_picks_per_cell = 2;
  CallLimits limits(options);
  absl::StatusOr<CallLimits::Slot> a = limits.AcquirePlanPicks("cells/a");
  absl::StatusOr<CallLimits::Slot> b = limits.AcquirePlanPicks("cells/a");
  ASSERT_TRUE(a.ok() && b.ok());
  absl::StatusOr<CallLimits::Slot> c = limits.AcquirePlanPicks("cells/a");
  ASSERT_TRUE(absl::IsResourceExhausted(c.status())) << c.status();
  EXPECT_NE(c.status().message().find("cells/a already has 2 PlanPicks running"), std::string::npos);
  EXPECT_TRUE(limits.AcquirePlanPicks("cells/b").ok()) << "another cell keeps its slots";
  EXPECT_EQ(limits.Running("cells/a"), 2);
  { CallLimits::Slot released = *std::move(a); }
  EXPECT_EQ(limits.Running("cells/a"), 1);
  EXPECT_TRUE(limits.AcquirePlanPicks("cells/a").ok());
  EXPECT_EQ(limits.Running("cells/b"), 0);
}

TEST(CallLimits, ZeroMeansNoPerCellLimit) {
  CallLimitsOptions options;
  options.max_plan_picks_per_cell = 0;
  CallLimits limits(options);
  std::vector<CallLimits::Slot> slots;
  for (int i = 0; i < 50; ++i) slots.push_back(*limits.AcquirePlanPicks("cells/a"));
  EXPECT_EQ(limits.Running("cells/a"), 50);
}

TEST(CallLimits, CapsAMissingOrLongerClientDeadline) {
  CallLimitsOptions options;
  options.max_deadline = std::chrono::seconds(30);
  CallLimits limits(options);
  const auto now = std::chrono::system_clock::now();
  EXPECT_EQ(limits.Deadline(std::chrono::system_clock::time_point::max(), now), now + std::chrono::seconds(30));
  EXPECT_EQ(limits.Deadline(now + std::chrono::hours(1), now), now + std::chrono::seconds(30));
  EXPECT_EQ(limits.Deadline(now + std::chrono::seconds(5), now), now + std::chrono::seconds(5));
  options.max_deadline = std::chrono::milliseconds(0);
  EXPECT_EQ(CallLimits(options).Deadline(std::chrono::system_clock::time_point::max(), now),
            std::chrono::system_clock::time_point::max());
}

}  // namespace
}  // namespace binpick::server
