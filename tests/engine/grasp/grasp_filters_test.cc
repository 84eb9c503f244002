#include "engine/grasp/grasp_filters.h"

#include <gtest/gtest.h>

#include "engine/geometry/angles.h"
#include "tests/engine/grasp/grasp_test_scene.h"

namespace binpick {
namespace {

const Eigen::Vector3d kDown_W = -Eigen::Vector3d::UnitZ();

TEST(GraspFilters, ApproachTiltIsTheAngleOfPlusZTFromWorldDown) {
  EXPECT_NEAR(ApproachTilt(grasp_test::TopDownTcp({0, 0, 0}), kDown_W), 0.0, 1e-12);
  EXPECT_NEAR(ApproachTilt(grasp_test::TopDownTcp({0, 0, 0}, 0.4), kDown_W), 0.4, 1e-12);
  EXPECT_NEAR(ApproachTilt(Eigen::Isometry3d::Identity(), kDown_W), kPi, 1e-12);  // +Z_T up
}

TEST(GraspFilters, PassesAPlannedConfidentCandidateWithinTheTiltLimit) {
  const GraspPlannerParams params;  // 30 deg
  EXPECT_EQ(FilterCandidate(0, 1, false, 0.9, 0.5, params), std::nullopt);
}

TEST(GraspFilters, RejectsInOrderNotPlannedThenLowConfidenceThenTilt) {
  GraspPlannerParams params;
  params.min_instance_score = 0.5;
  const double too_tilted = params.max_tilt_rad + 0.1;
  auto r = FilterCandidate(1, 1, false, 0.1, too_tilted, params);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, GraspRejection::kNotPlanned);
  EXPECT_EQ(r->detail, "beyond max_instances");
  r = FilterCandidate(0, 1, true, 0.9, 0.0, params);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->detail, "deadline passed");
  r = FilterCandidate(0, 1, false, 0.1, too_tilted, params);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, GraspRejection::kLowConfidence);
  r = FilterCandidate(0, 1, false, 0.9, too_tilted, params);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, GraspRejection::kTilt);
  EXPECT_NE(r->detail.find(" deg > 30 deg"), std::string::npos) << r->detail;
}

}  // namespace
}  // namespace binpick
