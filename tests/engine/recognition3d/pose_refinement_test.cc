#include "engine/recognition3d/pose_refinement.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

// The true pose, and one 3.6 mm and 3 degrees off it.
class PoseRefinementTest : public testing_parts::OneElbowTest {
 protected:
  void SetUp() override {
    OneElbowTest::SetUp();
    const Eigen::Vector3d c = X_SO * scene.model->centre_O().cast<double>();
    X_SO_off = Eigen::Translation3d(0.003, -0.002, 0.0) * Eigen::Translation3d(c) *
               Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()) * Eigen::Translation3d(-c) * X_SO;
  }
  Eigen::Isometry3d X_SO_off = Eigen::Isometry3d::Identity();
};

TEST_F(PoseRefinementTest, PullsAPerturbedPoseOntoThePart) {
  const RoiContainment roi(*scene.model, scene.params.roi_S, scene.params.roi_containment_rel);
  const PoseRefinement refinement(*scene.model, scene.scene_S, scene.params.icp, roi);
  const std::optional<IcpResult> icp = refinement.Refine(X_SO_off, &result);
  ASSERT_TRUE(icp.has_value());
  EXPECT_TRUE(icp->ok);
  const PoseDistance before = SymmetricPoseDistance(X_SO_off, X_SO, scene.model->symmetry());
  const PoseDistance after = SymmetricPoseDistance(icp->X_SO, X_SO, scene.model->symmetry());
  EXPECT_LT(after.rotation_rad, 0.2 * before.rotation_rad);
  EXPECT_LT(after.translation_m, 0.6 * before.translation_m);
  EXPECT_LT(icp->rms_m, 0.001);
  EXPECT_EQ(result.rejected_by_test + result.rejected_by_roi, 0);
  EXPECT_GT(result.refine_s, 0.0);
}

TEST_F(PoseRefinementTest, RejectsAPoseWithoutSceneSupportAsFailingTheTest) {
  const RoiContainment roi(*scene.model, scene.params.roi_S, scene.params.roi_containment_rel);
  const PoseRefinement refinement(*scene.model, scene.scene_S, scene.params.icp, roi);
  const Eigen::Isometry3d X_SO_away = Eigen::Translation3d(0.0, 0.0, -0.5) * X_SO;  // in mid-air
  EXPECT_FALSE(refinement.Refine(X_SO_away, &result).has_value());
  EXPECT_EQ(result.rejected_by_test, 1);
  EXPECT_EQ(result.rejected_by_roi, 0);
}

TEST_F(PoseRefinementTest, RejectsARefinedPoseOutsideTheBox) {
  // A box covering only the other half of the bin.
  Eigen::AlignedBox3d half_S = *scene.params.roi_S;
  const Eigen::Vector3d c = X_SO * scene.model->centre_O().cast<double>();
  if (c.x() > half_S.center().x()) {
    half_S.max().x() = half_S.center().x() - 0.1;
  } else {
    half_S.min().x() = half_S.center().x() + 0.1;
  }
  const RoiContainment roi(*scene.model, half_S, scene.params.roi_containment_rel);
  const PoseRefinement refinement(*scene.model, scene.scene_S, scene.params.icp, roi);
  EXPECT_FALSE(refinement.Refine(X_SO_off, &result).has_value());
  EXPECT_EQ(result.rejected_by_roi, 1);
  EXPECT_EQ(result.rejected_by_test, 0);
}

}  // namespace
}  // namespace binpick
