#include "engine/recognition3d/pose_acceptance.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

using PoseAcceptanceTest = testing_parts::OneElbowTest;

TEST_F(PoseAcceptanceTest, AcceptsTheTruePoseAndScoresWhatItExplains) {
  const PoseAcceptance acceptance(*scene.model, *scene.range, scene.params);
  const std::optional<VerificationResult> v = acceptance.Test(X_SO, &result);
  ASSERT_TRUE(v.has_value());
  EXPECT_TRUE(v->accepted);
  EXPECT_EQ(result.rejected_by_test, 0);
  EXPECT_GT(result.verify_s, 0.0);
  const double refine_points = static_cast<double>(scene.model->refine_points_O().size());
  EXPECT_DOUBLE_EQ(acceptance.Score(*v), v->inlier_fraction * v->explained / refine_points);
  EXPECT_GT(acceptance.Score(*v), 0.2);
}

TEST_F(PoseAcceptanceTest, RejectsAFloatingPoseAndCountsIt) {
  const PoseAcceptance acceptance(*scene.model, *scene.range, scene.params);
  Eigen::Isometry3d lifted = X_SO;
  lifted.translation() *= 0.8;
  EXPECT_FALSE(acceptance.Test(lifted, &result).has_value());
  EXPECT_EQ(result.rejected_by_test, 1);
}

TEST_F(PoseAcceptanceTest, TestsAtTheDetectionsSignificanceNotTheVerificationDefault) {
  const PoseAcceptance acceptance(*scene.model, *scene.range, scene.params);
  const std::optional<VerificationResult> v = acceptance.Test(X_SO, &result);
  ASSERT_TRUE(v.has_value());
  ASSERT_GT(v->p_value, 0.0);
  DetectionParams strict = scene.params;
  strict.significance = 0.5 * v->p_value;
  strict.verification.significance = 0.9;  // overridden
  EXPECT_FALSE(PoseAcceptance(*scene.model, *scene.range, strict).Test(X_SO, &result).has_value());
}

}  // namespace
}  // namespace binpick
