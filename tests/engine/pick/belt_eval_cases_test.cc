// The images of binpick-eval-2d (engine/sim/belt_eval_images.h) on which session 7's engine offered grasps it
// should not have, or refused parts it should have offered, each a cause fixed in the engine (issue 17):
// - a part dimmer than a condition's pair beside it was cut above its own midpoint level, its pose 1.1-2.1 deg off
//   (engine/recognition2d/blob_own_threshold.h);
// - a footprint on a neighbour's outline passed the pixel check (the neighbour's pixels in the grasped part's
//   margin, its rim lost to the threshold): neighbours are checked by their posed outlines
//   (engine/pick/belt_neighbour_filter.h), and a neighbour's rim at the edge of the footprint's box was counted as
//   foreign foreground (its margin was drawn inside the box only);
// - two parts in contact were taken for overlapping (a sliver of pose error shared along the contact line).
// An eval image is named by its seed: seed s is image k = (s - 1) % 100 of cell (s - 1) / 100, the cells in the
// eval's order (4 lamps day, noon, night, then 3 lamps, ...).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "engine/geometry/angles.h"
#include "engine/pick/belt_gripper_footprint.h"
#include "engine/pick/belt_neighbour_filter.h"
#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/plan_picks.h"
#include "engine/sim/belt_eval_images.h"
#include "tests/engine/pick/pick_test_scenes.h"

namespace binpick {
namespace {

SyntheticConveyorImage EvalImage(uint32_t seed) {
  const int cell = static_cast<int>(seed - 1) / 100, k = static_cast<int>(seed - 1) % 100;
  const TimeOfDay times[3] = {TimeOfDay::kDay, TimeOfDay::kNoon, TimeOfDay::kNight};
  absl::StatusOr<SyntheticConveyorImage> image =
      RenderSyntheticConveyorImage(MakeLPipeJointShape(), BeltEvalImageParams(4 - cell / 3, times[cell % 3], k), seed);
  EXPECT_TRUE(image.ok()) << image.status();
  return *std::move(image);
}

// The eval's images of a condition alone (no part placed apart): seed kBeltEvalAloneSeedBase + 1 + i is image
// j = i % 20 of cell i / 20, the cells in the same order.
SyntheticConveyorImage EvalAloneImage(uint32_t seed) {
  const int i = static_cast<int>(seed - kBeltEvalAloneSeedBase - 1), cell = i / 20;
  const TimeOfDay times[3] = {TimeOfDay::kDay, TimeOfDay::kNoon, TimeOfDay::kNight};
  absl::StatusOr<SyntheticConveyorImage> image = RenderSyntheticConveyorImage(
      MakeLPipeJointShape(), BeltEvalAloneImageParams(4 - cell / 3, times[cell % 3], i % 20), seed);
  EXPECT_TRUE(image.ok()) << image.status();
  return *std::move(image);
}

const PlanarPartDetector& Detector() {
  static const PlanarPartDetector detector =
      pick_test::LJointDetector(PlanarDetectionParamsForPick(pick_test::BeltCell().roi_px, false, 0));
  return detector;
}

// Index of the detection within 1 mm / 1 deg of `truth`, or -1.
int DetectionOf(const PlanarDetectionResult& r, const SyntheticPartTruth& truth) {
  for (size_t i = 0; i < r.detections.size(); ++i) {
    const PlanePose2d& p = r.detections[i].pose_W;
    if (std::hypot(p.x_m - truth.pose_W.x_m, p.y_m - truth.pose_W.y_m) <= 1e-3 &&
        std::abs(WrapAngle(p.yaw_rad - truth.pose_W.yaw_rad)) <= 1.0 * kDegToRad) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

TEST(BeltEvalCases, APartDimmerThanThePairBesideItKeepsItsPose) {
  for (uint32_t seed : {342u, 827u, 1127u, 1190u}) {  // median level 110 beside a pair at 155 (seed 342)
    const SyntheticConveyorImage image = EvalImage(seed);
    absl::StatusOr<PlanarDetectionResult> r = Detector().Detect(image.gray, pick_test::BeltCell().H_WI);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_GE(DetectionOf(*r, image.parts[0]), 0) << "seed " << seed << ": the part placed apart";
  }
}

// The eval's pick of one image: the demo part's grasp points, the demo gripper, the belt cell.
absl::StatusOr<PickResult> PickEvalImage(const SyntheticConveyorImage& image) {
  PickRequest request;
  request.scene.gray = &image.gray;
  request.part.name = "parts/demo-l-joint";
  request.part.grasp_points = bench::DemoGraspPoints();
  request.part.detector = &Detector();
  request.gripper.X_GT = bench::DemoX_GT();
  request.gripper.model = &pick_test::DemoGripper();
  request.cell = pick_test::BeltCell();
  PickStageClock clock = pick_test::MinuteClock();
  return PlanPicks(request, &clock);
}

TEST(BeltEvalCases, NoGraspIsOfferedWhoseFootprintReachesAnotherPart) {
  const std::vector<cv::Point2d> footprint_T =
      BeltGripperFootprintT(pick_test::DemoGripper().collision_mesh_B(), kBeltFootprintSlabM);
  int grasps = 0;
  for (uint32_t seed : {296u, 827u, 890u, 1127u}) {
    const SyntheticConveyorImage image = EvalImage(seed);
    absl::StatusOr<PickResult> reply = PickEvalImage(image);
    ASSERT_TRUE(reply.ok()) << reply.status();
    for (const PickGrasp& g : reply->grasps) {
      ++grasps;
      const PickDetection& d = reply->detections[g.detection_id];
      for (const SyntheticPartTruth& other : image.parts) {
        const double dx = d.X_WO.translation().x() - other.pose_W.x_m, dy = d.X_WO.translation().y() - other.pose_W.y_m;
        if (std::hypot(dx, dy) < 5e-3) continue;  // the grasped part itself
        EXPECT_GT(FootprintGapM(FootprintW(footprint_T, g.X_WT), other.outline_W), 1e-3)
            << "seed " << seed << ": " << g.grasp_point << " of detection " << g.detection_id;
      }
    }
  }
  EXPECT_GE(grasps, 8);  // the parts apart and the clear grasps of the pairs are still offered
}

// Seed 836 (2 lamps, night, a touching pair with debris): part 2's arm_y_end keeps 3.10 mm from its neighbour, but
// the footprint check drew the parts' margins inside the footprint's box only, so 4 px of the neighbour's rim at the
// box's edge counted as foreign foreground and every grasp on it was refused (engine/pick/belt_gripper_footprint.cc).
TEST(BeltEvalCases, ANeighboursRimAtTheEdgeOfTheFootprintsBoxDoesNotRefuseAClearGrasp) {
  const SyntheticConveyorImage image = EvalImage(836);
  absl::StatusOr<PickResult> reply = PickEvalImage(image);
  ASSERT_TRUE(reply.ok()) << reply.status();
  const std::vector<cv::Point2d> footprint_T =
      BeltGripperFootprintT(pick_test::DemoGripper().collision_mesh_B(), kBeltFootprintSlabM);
  int on_part_2 = 0;
  for (const PickGrasp& g : reply->grasps) {
    const PickDetection& d = reply->detections[g.detection_id];
    const SyntheticPartTruth& truth = image.parts[2];
    if (std::hypot(d.X_WO.translation().x() - truth.pose_W.x_m, d.X_WO.translation().y() - truth.pose_W.y_m) > 1e-3) {
      continue;
    }
    ++on_part_2;
    for (size_t o = 0; o < image.parts.size(); ++o) {
      if (o == 2) continue;
      EXPECT_GE(FootprintGapM(FootprintW(footprint_T, g.X_WT), image.parts[o].outline_W), kNeighbourClearanceM)
          << g.grasp_point << " against part " << o;
    }
  }
  EXPECT_GE(on_part_2, 1);
}

bool HasRejection(const PickResult& reply, PickRejectionReason reason) {
  return std::any_of(reply.rejections.begin(), reply.rejections.end(),
                     [&](const PickRejection& r) { return r.reason == reason; });
}

// A part cut by the border whose piece in view is smaller than a speck (15 % of the part) was not seen at all, so
// the 5 eval images of a cut part alone showing such a sliver said NO_PARTS with a part in view. A piece at the
// border of >= 2 % of the part, a quarter of its thickness deep and bright like a part is a partial now: NOT_PICKABLE
// (a belt loop looks again, shakes, and at worst stops with "nothing pickable", never "belt empty"). The debris-alone
// images whose lamp reflections touch the border (glare, streaks) stay NO_PARTS.
TEST(BeltEvalCases, ASliverOfAPartCutByTheBorderIsNotPickableNotNoParts) {
  for (uint32_t seed : {100031u, 100045u, 100125u, 100145u, 100211u}) {
    const SyntheticConveyorImage image = EvalAloneImage(seed);
    ASSERT_EQ(image.parts.size(), 1u);
    ASSERT_TRUE(image.parts[0].cut_by_border) << seed;
    absl::StatusOr<PickResult> reply = PickEvalImage(image);
    ASSERT_TRUE(reply.ok()) << reply.status();
    EXPECT_EQ(reply->status, PickStatus::kNotPickable) << "seed " << seed;
    EXPECT_TRUE(HasRejection(*reply, PickRejectionReason::kTouchesBorder)) << "seed " << seed;
    EXPECT_TRUE(reply->grasps.empty()) << "seed " << seed;
  }
  for (uint32_t seed : {100156u, 100164u, 100170u, 100190u, 100204u, 100216u, 100230u}) {
    const SyntheticConveyorImage image = EvalAloneImage(seed);
    ASSERT_TRUE(image.parts.empty()) << seed;
    absl::StatusOr<PickResult> reply = PickEvalImage(image);
    ASSERT_TRUE(reply.ok()) << reply.status();
    EXPECT_EQ(reply->status, PickStatus::kNoParts) << "seed " << seed;
  }
}

TEST(BeltEvalCases, PartsInContactAreNotOverlappingAndPartsOnEachOtherAre) {
  for (uint32_t seed : {478u, 857u, 445u, 627u, 709u, 827u, 1127u}) {
    const SyntheticConveyorImage image = EvalImage(seed);
    absl::StatusOr<PlanarDetectionResult> r = Detector().Detect(image.gray, pick_test::BeltCell().H_WI);
    ASSERT_TRUE(r.ok()) << r.status();
    for (size_t t = 1; t < image.parts.size(); ++t) {  // the condition's pair
      const int d = DetectionOf(*r, image.parts[t]);
      ASSERT_GE(d, 0) << "seed " << seed << " part " << t;
      EXPECT_EQ(r->detections[d].overlapped, image.parts[t].overlapped) << "seed " << seed << " part " << t;
    }
  }
}

// Parts lying against each other are refined once more without the blob's edge at their contact (their notch
// follows neither outline; engine/recognition2d/multi_part_search.h): over the touching and contact pairs of the
// eval's first four cells (48 images, 96 parts) the median yaw error of their detections is 0.091 deg (0.111 deg
// without it, with the first part found also pulled by its neighbour's points).
TEST(BeltEvalCases, PartsLyingAgainstEachOtherAreRefinedAwayFromTheirContact) {
  std::vector<double> yaw_err_deg;
  for (int cell = 0; cell < 4; ++cell) {
    for (int k : {2, 20, 38, 56, 74, 92, 5, 23, 41, 59, 77, 95}) {  // touching 0-2 mm, then in contact
      const uint32_t seed = static_cast<uint32_t>(cell * 100 + k + 1);
      const SyntheticConveyorImage image = EvalImage(seed);
      absl::StatusOr<PlanarDetectionResult> r = Detector().Detect(image.gray, pick_test::BeltCell().H_WI);
      ASSERT_TRUE(r.ok()) << r.status();
      for (size_t t = 1; t < image.parts.size(); ++t) {
        for (const PlanarDetection& d : r->detections) {
          const double dyaw = std::abs(WrapAngle(d.pose_W.yaw_rad - image.parts[t].pose_W.yaw_rad)) / kDegToRad;
          if (std::hypot(d.pose_W.x_m - image.parts[t].pose_W.x_m, d.pose_W.y_m - image.parts[t].pose_W.y_m) < 5e-3 &&
              dyaw < 5.0) {
            yaw_err_deg.push_back(dyaw);
          }
        }
      }
    }
  }
  ASSERT_GE(yaw_err_deg.size(), 90u);
  std::nth_element(yaw_err_deg.begin(), yaw_err_deg.begin() + yaw_err_deg.size() / 2, yaw_err_deg.end());
  const double median_deg = yaw_err_deg[yaw_err_deg.size() / 2];
  std::printf("median yaw error of %zu pair detections: %.4f deg\n", yaw_err_deg.size(), median_deg);
  EXPECT_LT(median_deg, 0.095);
}

// The soak's last belt part (tools/ha_soak.py, binpick-belt-drain): one part alone on a belt without reflections
// covers < 1 % of the ROI; the stretch to p99 clipped it and its blob grew to 1.2 times the part (UNKNOWN_OBJECT,
// binpick-cell called for help). The part far from the camera (the belt's left end, smallest in the image) alone.
TEST(BeltEvalCases, APartAloneOnABeltWithoutReflectionsIsFoundAtItsSize) {
  int far_parts = 0;
  for (uint32_t seed = 1; seed <= 40; ++seed) {
    SyntheticConveyorParams params;
    params.belt_highlights = 0;
    absl::StatusOr<SyntheticConveyorImage> image = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, seed);
    ASSERT_TRUE(image.ok()) << image.status();
    absl::StatusOr<PlanarDetectionResult> r = Detector().Detect(image->gray, pick_test::BeltCell().H_WI);
    ASSERT_TRUE(r.ok()) << r.status();
    const int d = DetectionOf(*r, image->parts[0]);
    ASSERT_GE(d, 0) << "seed " << seed;
    EXPECT_LT(r->detections[d].area_ratio, 1.05) << "seed " << seed;
    far_parts += image->parts[0].pose_W.x_m < 0.45;
  }
  EXPECT_GE(far_parts, 5);
}

}  // namespace
}  // namespace binpick
