// The failure memory's match (engine/pick/failure_memory.h): same part, same grasp point, within 10 mm.
#include "engine/pick/failure_memory.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

const Eigen::Vector3d kP_W(0.3, 0.1, 0.02);

TEST(FailureMemory, MatchesTheSamePartAndGraspPointWithinTenMillimetres) {
  const std::vector<RecentFailure> failures = {{"parts/a", "top", kP_W + Eigen::Vector3d(0, 0.0099, 0), 1, "x"}};
  EXPECT_EQ(FindRecentFailure(failures, "parts/a", "top", kP_W), &failures[0]);
}

TEST(FailureMemory, IgnoresAnotherPartAnotherGraspPointOrTenMillimetresAway) {
  const std::vector<RecentFailure> failures = {{"parts/b", "top", kP_W, 1, "x"},
                                               {"parts/a", "side", kP_W, 1, "x"},
                                               {"parts/a", "top", kP_W + Eigen::Vector3d(0, 0, 0.0101), 1, "x"}};
  EXPECT_EQ(FindRecentFailure(failures, "parts/a", "top", kP_W), nullptr);
}

TEST(FailureMemory, ReturnsTheFirstMatchInTheGivenOrder) {
  const std::vector<RecentFailure> failures = {{"parts/a", "top", kP_W, 20, "newest"},
                                               {"parts/a", "top", kP_W, 10, "older"}};
  const RecentFailure* found = FindRecentFailure(failures, "parts/a", "top", kP_W);
  ASSERT_NE(found, nullptr);
  EXPECT_EQ(found->reason, "newest");
}

}  // namespace
}  // namespace binpick
