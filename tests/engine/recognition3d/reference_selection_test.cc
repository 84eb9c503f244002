#include "engine/recognition3d/reference_selection.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(ReferenceSelection, HandsOutInOrderSkippingClaimedPoints) {
  const std::vector<int32_t> order = {7, 3, 9, 1, 4};
  ReferenceSelection refs(order, 100);
  const auto claimed = [](int32_t i) { return i == 3 || i == 1; };
  EXPECT_EQ(refs.Next(claimed), 7);
  EXPECT_EQ(refs.Next(claimed), 9);
  EXPECT_FALSE(refs.exhausted());
  EXPECT_EQ(refs.Next(claimed), 4);
  EXPECT_TRUE(refs.exhausted());
  EXPECT_EQ(refs.Next(claimed), -1);
  EXPECT_EQ(refs.handed_out(), 3);  // the skipped ones do not count
}

TEST(ReferenceSelection, StopsAtMaxReferences) {
  const std::vector<int32_t> order = {0, 1, 2, 3};
  ReferenceSelection refs(order, 2);
  const auto none = [](int32_t) { return false; };
  EXPECT_EQ(refs.Next(none), 0);
  EXPECT_EQ(refs.Next(none), 1);
  EXPECT_TRUE(refs.exhausted());
  EXPECT_EQ(refs.Next(none), -1);
  EXPECT_EQ(refs.handed_out(), 2);
}

TEST(ReferenceSelection, ClaimedPointsLaterInTheOrderAreSkippedWhenReached) {
  const std::vector<int32_t> order = {0, 1, 2};
  ReferenceSelection refs(order, 10);
  bool claimed_two = false;
  const auto claimed = [&](int32_t i) { return claimed_two && i == 2; };
  EXPECT_EQ(refs.Next(claimed), 0);
  claimed_two = true;  // an instance accepted in between claims point 2
  EXPECT_EQ(refs.Next(claimed), 1);
  EXPECT_EQ(refs.Next(claimed), -1);
  EXPECT_TRUE(refs.exhausted());
}

}  // namespace
}  // namespace binpick
