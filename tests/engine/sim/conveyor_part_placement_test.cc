#include "engine/sim/conveyor_part_placement.h"

#include <gtest/gtest.h>

#include "engine/sim/planar_outline_gap.h"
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

namespace binpick {
namespace {

// Issue 17's conditions: touching pairs 0..2 mm apart (or in contact) without overlap, overlapping pairs with the
// partner on top, parts cut by the left or right border; the truth says which are pickable.
TEST(ConveyorPartPlacement, ConditionsPlaceTouchingOverlappingAndCutPartsWithTruthOfWhatIsPickable) {
  const PlanarShape shape = MakeLPipeJointShape();
  const cv::Rect belt(0, 40, 640, 400);
  const cv::Matx33d H_WI = SeedConveyorHomography();
  int touching = 0, contact = 0, overlapping = 0, cut = 0;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    auto placed = PlaceConveyorParts(shape, 1, false, belt, H_WI, rng);
    ASSERT_TRUE(placed.ok()) << placed.status();
    ConveyorConditions cond;
    cond.touching_pairs = 1;
    cond.contact = seed % 2 == 0;
    cond.overlapping_pairs = 1;
    cond.cut_parts = 1;
    ASSERT_TRUE(PlaceConveyorConditions(shape, cond, false, belt, H_WI, rng, &*placed).ok()) << seed;
    ASSERT_EQ(placed->size(), 6u);
    const auto& p = *placed;
    EXPECT_TRUE(p[0].truth.pickable());
    // The touching pair.
    EXPECT_EQ(p[1].truth.neighbour, 2);
    EXPECT_EQ(p[2].truth.neighbour, 1);
    EXPECT_FALSE(OutlinesOverlap(p[1].truth.outline_W, p[2].truth.outline_W));
    const double gap = OutlineGapM(p[1].truth.outline_W, p[2].truth.outline_W);
    EXPECT_NEAR(p[1].truth.gap_to_neighbour_m, gap, 1e-12);
    EXPECT_LE(gap, cond.contact ? 1e-5 : 0.002 + 1e-5);
    EXPECT_TRUE(p[1].truth.pickable() && p[2].truth.pickable());
    touching += !cond.contact;
    contact += cond.contact;
    // The overlapping pair.
    EXPECT_TRUE(OutlinesOverlap(p[3].truth.outline_W, p[4].truth.outline_W));
    EXPECT_TRUE(p[3].truth.overlapped && p[4].truth.overlapped && p[4].truth.on_top && !p[3].truth.on_top);
    EXPECT_FALSE(p[3].truth.pickable() || p[4].truth.pickable());
    overlapping += 1;
    // The cut part crosses u = 0 or u = 640 and keeps some of itself in view.
    double lo = 1e9, hi = -1e9;
    for (const cv::Point2d& q : p[5].rings_I[0]) { lo = std::min(lo, q.x); hi = std::max(hi, q.x); }
    EXPECT_TRUE((lo < 0 && hi > 2) || (hi > 640 && lo < 638)) << lo << " " << hi;
    EXPECT_TRUE(p[5].truth.cut_by_border && !p[5].truth.pickable());
    cut += 1;
  }
  EXPECT_GT(touching, 0);
  EXPECT_GT(contact, 0);
}

TEST(ConveyorPartPlacement, OutlineGapIsZeroForOverlapAndTheEdgeDistanceOtherwise) {
  const std::vector<cv::Point2d> a = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const std::vector<cv::Point2d> b = {{1.5, 0.2}, {2, 0.2}, {2, 0.8}, {1.5, 0.8}};
  const std::vector<cv::Point2d> c = {{0.5, 0.5}, {3, 0.5}, {3, 3}, {0.5, 3}};
  const std::vector<cv::Point2d> touching = {{1, 0}, {2, 0}, {2, 1}, {1, 1}};
  EXPECT_NEAR(OutlineGapM(a, b), 0.5, 1e-12);
  EXPECT_FALSE(OutlinesOverlap(a, b));
  EXPECT_TRUE(OutlinesOverlap(a, c));
  EXPECT_EQ(OutlineGapM(a, c), 0.0);
  EXPECT_FALSE(OutlinesOverlap(a, touching));
  EXPECT_EQ(OutlineGapM(a, touching), 0.0);
}

}  // namespace
}  // namespace binpick
