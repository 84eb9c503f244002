#include "engine/grasp/grasp_pose_collision.h"

#include <gtest/gtest.h>

#include "tests/engine/grasp/grasp_stage_scene.h"

namespace binpick {
namespace {

using grasp_test::Box;
using grasp_test::MakeStageScene;

TEST(GraspPoseCollision, AFreeGraspPoseIsClearWithItsClearance) {
  auto s = MakeStageScene({});
  ASSERT_EQ(s->candidates.candidates.size(), 1u);
  const GraspPoseTestResult r = TestGraspPose(s->candidates.candidates[0], *s->scene, s->input, s->params);
  EXPECT_FALSE(r.rejection.has_value()) << r.rejection->detail;
  EXPECT_GT(r.ray.rays_cast, 0);
  EXPECT_GT(r.ray.clearance_m, 0.0);
}

TEST(GraspPoseCollision, ANeighbourInTheFingerIsCloudCollision) {
  auto s = MakeStageScene({Box({0.029, -0.1, 0.0}, {0.04, 0.1, 0.05})});
  const GraspPoseTestResult r = TestGraspPose(s->candidates.candidates[0], *s->scene, s->input, s->params);
  ASSERT_TRUE(r.rejection.has_value());
  EXPECT_EQ(r.rejection->reason, GraspRejection::kCloudCollision);
  EXPECT_TRUE(r.ray.collides());
}

TEST(GraspPoseCollision, TheKnownBinIsTestedBeforeTheCloud) {
  const TriangleMesh wall_W = Box({0.029, -0.1, 0.0}, {0.04, 0.1, 0.05});
  auto s = MakeStageScene({wall_W}, &wall_W);
  const GraspPoseTestResult r = TestGraspPose(s->candidates.candidates[0], *s->scene, s->input, s->params);
  ASSERT_TRUE(r.rejection.has_value());
  EXPECT_EQ(r.rejection->reason, GraspRejection::kBinCollision);
  EXPECT_EQ(r.ray.rays_cast, 0);  // the cloud test did not run
}

TEST(GraspPoseCollision, SuctionFacePlaneLiesOnGsFaceShiftedOutOfThePart) {
  const Eigen::Isometry3d X_WG = grasp_test::TopDownTcp({0.0, 0.0, 0.02});  // +Z_G = -Z_W, into the part
  const SuctionFacePlane plane = SuctionFacePlaneAt(X_WG, 0.0015);
  EXPECT_TRUE(plane.normal_W.isApprox(-Eigen::Vector3f::UnitZ(), 1e-6f));
  EXPECT_NEAR(plane.offset_W, -0.0215f, 1e-7f);
  const auto beyond = [&](float z) { return plane.normal_W.dot(Eigen::Vector3f(0.0f, 0.0f, z)) > plane.offset_W; };
  EXPECT_TRUE(beyond(0.021f));   // 1 mm above the face: a flush neighbour's noise, ignored
  EXPECT_FALSE(beyond(0.025f));  // 5 mm above: in the cup's way
}

TEST(GraspPoseCollision, ASuctionCupOverTheEdgeDoesNotSeal) {
  auto s = MakeStageScene({});
  s->input.suction_lip_radius_m = 0.02;  // wider than the 26 mm part
  const GraspPoseTestResult r = TestGraspPose(s->candidates.candidates[0], *s->scene, s->input, s->params);
  ASSERT_TRUE(r.rejection.has_value());
  EXPECT_EQ(r.rejection->reason, GraspRejection::kNoSeal);
  EXPECT_NE(r.rejection->detail.find("sectors on the face"), std::string::npos) << r.rejection->detail;
}

}  // namespace
}  // namespace binpick
