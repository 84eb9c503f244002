#include "engine/grasp/grasp_removal.h"

#include <gtest/gtest.h>

#include "tests/engine/grasp/grasp_stage_scene.h"

namespace binpick {
namespace {

using Failure = RemovalSimulationResult::Failure;

TEST(GraspRemoval, RemovalRejectionNamesThePathAndTheObstacle) {
  RemovalSimulationResult removal;
  EXPECT_EQ(RemovalRejection(removal), std::nullopt);
  removal.failure = Failure::kApproachBin;
  removal.failed_at_m = 0.012;
  auto r = RemovalRejection(removal);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, GraspRejection::kApproachPath);
  EXPECT_EQ(r->detail, "bin blocks the approach 12 mm after the pre-grasp pose");
  removal.failure = Failure::kRetreatCloud;
  removal.failed_at_m = 0.035;
  r = RemovalRejection(removal);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, GraspRejection::kRetreatPath);
  EXPECT_EQ(r->detail, "cloud blocks the retreat at 35 mm");
}

TEST(GraspRemoval, AFreeGraspIsRemovedClear) {
  auto s = grasp_test::MakeStageScene({});
  const GraspRemovalTestResult r = TestGraspRemoval(s->candidates.candidates[0], s->input.instances[0].X_WO,
                                                    *s->scene, s->input, s->params);
  EXPECT_FALSE(r.rejection.has_value()) << r.rejection->detail;
  EXPECT_GT(r.removal.poses_tested, 0);
}

TEST(GraspRemoval, ABinLipOverThePartBlocksTheRetreat) {
  TriangleMesh bin_W = grasp_test::Box({-0.16, -0.16, -0.02}, {0.16, 0.16, -0.01});
  bin_W.Append(grasp_test::Box({-0.05, -0.05, 0.15}, {0.05, 0.05, 0.16}));  // 150 mm up, not seen
  auto s = grasp_test::MakeStageScene({}, &bin_W);
  const GraspRemovalTestResult r = TestGraspRemoval(s->candidates.candidates[0], s->input.instances[0].X_WO,
                                                    *s->scene, s->input, s->params);
  ASSERT_TRUE(r.rejection.has_value());
  EXPECT_EQ(r.rejection->reason, GraspRejection::kRetreatPath);
  EXPECT_EQ(r.removal.failure, Failure::kRetreatBin);
}

}  // namespace
}  // namespace binpick
