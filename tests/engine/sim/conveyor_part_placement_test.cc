#include "engine/sim/conveyor_part_placement.h"

#include <gtest/gtest.h>

#include "engine/sim/synthetic_conveyor_image.h"

namespace binpick {
namespace {

TEST(ConveyorPartPlacement, PartsLieOnTheBeltApartAndTheirTruthMapsToTheImageThroughTheHomography) {
  const PlanarShape shape = MakeTBracketShape();
  const cv::Rect belt(0, 40, 640, 400);
  const cv::Matx33d H_WI = SeedConveyorHomography();
  std::mt19937 rng(11);
  auto parts = PlaceConveyorParts(shape, 4, /*allow_mirrored=*/true, belt, H_WI, rng);
  ASSERT_TRUE(parts.ok()) << parts.status();
  ASSERT_EQ(parts->size(), 4u);
  for (size_t i = 0; i < parts->size(); ++i) {
    const PlacedConveyorPart& part = (*parts)[i];
    ASSERT_EQ(part.rings_I.size(), shape.rings.size());
    for (const auto& ring : part.rings_I) {
      for (const cv::Point2d& p_I : ring) {
        EXPECT_GE(p_I.x, belt.x + 4.0);
        EXPECT_LE(p_I.x, belt.br().x - 1 - 4.0);
        EXPECT_GE(p_I.y, belt.y + 4.0);
        EXPECT_LE(p_I.y, belt.br().y - 1 - 4.0);
      }
    }
    auto p_W = ApplyHomography(H_WI, part.truth.pose_I.p_I);
    ASSERT_TRUE(p_W.ok());
    EXPECT_NEAR(p_W->x, part.truth.pose_W.x_m, 1e-9);
    EXPECT_NEAR(p_W->y, part.truth.pose_W.y_m, 1e-9);
    for (size_t j = 0; j < i; ++j) {
      const PlacedConveyorPart& other = (*parts)[j];
      EXPECT_GE(cv::norm(part.centre_I - other.centre_I), part.radius_px + other.radius_px + 4.0);
    }
  }
}

TEST(ConveyorPartPlacement, MorePartsThanTheBeltHoldsIsInvalidArgument) {
  std::mt19937 rng(1);
  auto parts = PlaceConveyorParts(MakeLPipeJointShape(), 60, false, cv::Rect(0, 40, 640, 400),
                                  SeedConveyorHomography(), rng);
  EXPECT_EQ(parts.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
