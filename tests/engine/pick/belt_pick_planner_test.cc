// The 2D pick's policy (engine/pick/belt_pick_planner.h) on synthetic conveyor images of the L joint: grasps within
// the cell's tilt limit (TILT otherwise), every other part independent, recently failed grasps refused at the same
// place only, NO_PARTS / POOR_IMAGE / NOT_PICKABLE.
#include "engine/pick/belt_pick_planner.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "engine/grasp/grasp_planner.h"
#include "engine/pick/belt_grasp_filter.h"
#include "engine/pick/plan_picks.h"
#include "tests/engine/pick/pick_test_scenes.h"

namespace binpick {
namespace {

// Three L joints on the belt in daylight (the seed's homography), and the detector a pick of them uses.
struct Belt {
  SyntheticConveyorImage image;
  PlanarPartDetector detector;
};
const Belt& ThreeParts() {
  static const Belt* belt = [] {
    SyntheticConveyorParams params;
    params.num_parts = 3;
    absl::StatusOr<SyntheticConveyorImage> image = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 7);
    EXPECT_TRUE(image.ok()) << image.status();
    return new Belt{*std::move(image), pick_test::LJointDetector(PlanarDetectionParamsForPick(
                                           pick_test::BeltCell().roi_px, false, 0))};
  }();
  return *belt;
}

PickRequest BeltRequest(const cv::Mat& gray, const PlanarPartDetector& detector) {
  PickRequest request;
  request.scene.gray = &gray;
  request.part.name = "parts/demo-l-joint";
  request.part.grasp_points = pick_test::Demo().grasp_points;
  request.part.detector = &detector;
  request.gripper.X_GT = bench::DemoX_GT();
  request.cell = pick_test::BeltCell();
  request.now_us = 1'000'000'000'000'000ll;
  return request;
}

absl::StatusOr<PickResult> Plan(const PickRequest& request) {
  PickStageClock clock = pick_test::MinuteClock();
  return PlanPicks(request, &clock);
}

int CountReason(const PickResult& result, PickRejectionReason reason) {
  return static_cast<int>(std::count_if(result.rejections.begin(), result.rejections.end(),
                                        [&](const PickRejection& r) { return r.reason == reason; }));
}

TEST(BeltPickPlanner, OffersGraspsWithinTheTiltLimitIndependentOfTheOtherParts) {
  absl::StatusOr<PickResult> result = Plan(BeltRequest(ThreeParts().image.gray, ThreeParts().detector));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->status, PickStatus::kGraspsFound);
  ASSERT_EQ(result->detections.size(), 3u);
  ASSERT_FALSE(result->grasps.empty());
  for (const PickGrasp& g : result->grasps) {
    EXPECT_LE(g.tilt_rad, kDefaultMaxTiltRad + 1e-9);
    std::vector<int> others;
    for (int d = 0; d < 3; ++d) {
      if (d != g.detection_id) others.push_back(d);
    }
    EXPECT_EQ(g.independent_of_detections, others);
  }
  // The side grasps (edge_*) approach horizontally on a part lying flat: refused.
  const int tilted = CountReason(*result, PickRejectionReason::kTilt);
  EXPECT_GT(tilted, 0);
  EXPECT_EQ(result->grasps.size() + tilted, 3 * pick_test::Demo().grasp_points.size());
  EXPECT_EQ(result->image_quality->verdict, ImageVerdict::kPartsFound);
}

TEST(BeltPickPlanner, TheCellsTiltLimitDecidesWhichGraspsAreTilted) {
  PickRequest request = BeltRequest(ThreeParts().image.gray, ThreeParts().detector);
  request.cell->max_tilt_rad = 90.0 * kDegToRad;
  absl::StatusOr<PickResult> steep_ok = Plan(request);
  ASSERT_TRUE(steep_ok.ok()) << steep_ok.status();
  request.cell->max_tilt_rad.reset();
  absl::StatusOr<PickResult> default_limit = Plan(request);
  ASSERT_TRUE(default_limit.ok()) << default_limit.status();
  EXPECT_LT(CountReason(*steep_ok, PickRejectionReason::kTilt), CountReason(*default_limit, PickRejectionReason::kTilt));
  EXPECT_GT(steep_ok->grasps.size(), default_limit->grasps.size());
}

TEST(BeltPickPlanner, RefusesARecentlyFailedGraspAtTheSamePlaceOnly) {
  PickRequest request = BeltRequest(ThreeParts().image.gray, ThreeParts().detector);
  absl::StatusOr<PickResult> first = Plan(request);
  ASSERT_TRUE(first.ok() && !first->grasps.empty());
  const PickGrasp best = first->grasps[0];
  const Eigen::Vector3d p_WT = best.X_WT.translation();
  const int64_t five_s_ago = request.now_us - 5'000'000;
  request.recent_failures = {
      {"parts/other", best.grasp_point, p_WT, five_s_ago, "empty gripper"},                          // other part
      {request.part.name, "no_such_point", p_WT, five_s_ago, "empty gripper"},                       // other point
      {request.part.name, best.grasp_point, p_WT + Eigen::Vector3d(0.011, 0, 0), five_s_ago, "dropped"},  // 11 mm off
  };
  absl::StatusOr<PickResult> unaffected = Plan(request);
  ASSERT_TRUE(unaffected.ok());
  EXPECT_EQ(CountReason(*unaffected, PickRejectionReason::kRecentlyFailed), 0);
  EXPECT_EQ(unaffected->grasps.size(), first->grasps.size());

  request.recent_failures.push_back(
      {request.part.name, best.grasp_point, p_WT + Eigen::Vector3d(0.009, 0, 0), five_s_ago, "empty gripper"});
  absl::StatusOr<PickResult> second = Plan(request);
  ASSERT_TRUE(second.ok());
  ASSERT_EQ(CountReason(*second, PickRejectionReason::kRecentlyFailed), 1);
  EXPECT_EQ(second->grasps.size(), first->grasps.size() - 1);
  const auto failed = std::find_if(second->rejections.begin(), second->rejections.end(), [](const PickRejection& r) {
    return r.reason == PickRejectionReason::kRecentlyFailed;
  });
  EXPECT_EQ(failed->detection_id, best.detection_id);
  EXPECT_EQ(failed->grasp_point, best.grasp_point);
  EXPECT_NE(failed->message.find("failed here 5 s ago (empty gripper)"), std::string::npos) << failed->message;
}

TEST(BeltPickPlanner, PartWithoutGraspPointsIsNotPickable) {
  PickRequest request = BeltRequest(ThreeParts().image.gray, ThreeParts().detector);
  request.part.grasp_points.clear();
  absl::StatusOr<PickResult> result = Plan(request);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->status, PickStatus::kNotPickable);
  EXPECT_EQ(CountReason(*result, PickRejectionReason::kNoGraspPoints), 1);
}

TEST(BeltPickPlanner, EmptyBeltIsNoParts) {
  SyntheticConveyorParams params;
  params.num_parts = 0;
  absl::StatusOr<SyntheticConveyorImage> empty = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 5);
  ASSERT_TRUE(empty.ok()) << empty.status();
  absl::StatusOr<PickResult> result = Plan(BeltRequest(empty->gray, ThreeParts().detector));
  ASSERT_TRUE(result.ok()) << result.status();
  std::string why;
  for (const PickRejection& r : result->rejections) why += " | " + r.message;
  EXPECT_EQ(result->status, PickStatus::kNoParts) << why;
  EXPECT_TRUE(result->detections.empty());
}

TEST(BeltPickPlanner, StatusTellsPoorImageFromNoPartsAndNotPickable) {
  EXPECT_EQ(BeltPickStatus(true, true, ImageVerdict::kPartsFound), PickStatus::kGraspsFound);
  EXPECT_EQ(BeltPickStatus(false, true, ImageVerdict::kPartsFound), PickStatus::kNotPickable);
  EXPECT_EQ(BeltPickStatus(false, false, ImageVerdict::kTooDark), PickStatus::kPoorImage);
  EXPECT_EQ(BeltPickStatus(false, false, ImageVerdict::kLowContrast), PickStatus::kPoorImage);
  EXPECT_EQ(BeltPickStatus(false, false, ImageVerdict::kNoPart), PickStatus::kNoParts);
}

TEST(BeltPickPlanner, DetectorParamsTakeTheCellsRoiAndDefaultToEightParts) {
  const PlanarDetectionParams open = PlanarDetectionParamsForPick(cv::Rect(0, 40, 640, 400), true, 0);
  EXPECT_EQ(open.roi_px, cv::Rect(0, 40, 640, 400));
  EXPECT_TRUE(open.allow_mirrored);
  EXPECT_EQ(open.max_detections, kDefaultBeltDetections);
  const PlanarDetectionParams named = PlanarDetectionParamsForPick(cv::Rect(0, 0, 0, 0), false, 3);
  EXPECT_TRUE(named.roi_px.empty());
  EXPECT_EQ(named.max_detections, 3);
}

TEST(BeltPickPlanner, ApproachTiltIsMeasuredFromWorldDown) {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();  // +Z_T = -Z_W
  EXPECT_NEAR(ApproachTiltRad(X_WT), 0.0, 1e-12);
  X_WT.linear() = Eigen::AngleAxisd(0.5 * kPi, Eigen::Vector3d::UnitY()).toRotationMatrix();  // horizontal
  EXPECT_NEAR(ApproachTiltRad(X_WT), 0.5 * kPi, 1e-12);
  EXPECT_DOUBLE_EQ(kDefaultMaxTiltRad, GraspPlannerParams().max_tilt_rad);  // the 3D planner's default too
}

}  // namespace
}  // namespace binpick
