// PickStageClock (engine/pick/pick_stage_clock.h): stage timings and the deadline between stages.
#include "engine/pick/pick_stage_clock.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(PickStageClock, RecordsStagesInOrderWithTotalLast) {
  PickStageClock clock(std::chrono::system_clock::now() + std::chrono::minutes(1));
  EXPECT_TRUE(clock.Done("resolve").ok());
  clock.Add("detect.voting", 0.25);
  EXPECT_TRUE(clock.Done("detect").ok());
  clock.Total();
  ASSERT_EQ(clock.timings().size(), 4u);
  EXPECT_EQ(clock.timings()[0].stage, "resolve");
  EXPECT_EQ(clock.timings()[1].stage, "detect.voting");
  EXPECT_DOUBLE_EQ(clock.timings()[1].seconds, 0.25);
  EXPECT_EQ(clock.timings()[3].stage, "total");
  EXPECT_GE(clock.timings()[3].seconds, clock.timings()[0].seconds + clock.timings()[2].seconds);
  EXPECT_GT(clock.SecondsLeft(), 50.0);
}

TEST(PickStageClock, DoneFailsWithDeadlineExceededNamingTheStageOncePassed) {
  PickStageClock clock(std::chrono::system_clock::now() - std::chrono::milliseconds(1));
  const absl::Status s = clock.Done("decode");
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(s.message().find("'decode'"), std::string::npos) << s;
  EXPECT_EQ(clock.timings().size(), 1u);  // the stage is recorded all the same
  EXPECT_LT(clock.SecondsLeft(), 0.0);
  EXPECT_LT(clock.SteadyDeadline(), StageClock::now());
}

}  // namespace
}  // namespace binpick
