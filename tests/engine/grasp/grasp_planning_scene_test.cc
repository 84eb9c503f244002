#include "engine/grasp/grasp_planning_scene.h"

#include <gtest/gtest.h>

#include "tests/engine/grasp/grasp_stage_scene.h"

namespace binpick {
namespace {

TEST(GraspPlanningScene, LabelsThePartsPointsAndBuildsTheHeldPartWithoutABin) {
  auto s = grasp_test::MakeStageScene({});
  EXPECT_GT(s->scene->cloud.num_explained_by(0), 1000);
  EXPECT_EQ(s->scene->cloud.num_explained_by(1), 0);
  EXPECT_EQ(s->scene->bin, nullptr);
  EXPECT_NEAR(s->scene->held_part_O.volume_m3(), 0.026 * 0.06 * 0.02, 1e-9);
  EXPECT_EQ(s->scene->held_part_O.num_clearance_shells(), 0);  // no clearance measured for the held part
}

TEST(GraspPlanningScene, BuildsTheBinSceneAndRecordsThePreparationTimes) {
  const TriangleMesh bin_W = grasp_test::Box({-0.16, -0.16, -0.02}, {0.16, 0.16, -0.01});
  auto s = grasp_test::MakeStageScene({}, &bin_W);
  ASSERT_NE(s->scene->bin, nullptr);
  EXPECT_EQ(s->scene->bin->num_components(), 1);
  GraspPlanStats stats;
  auto again = PrepareGraspPlanningScene(s->input, s->params, StageClock::now(), &stats);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_GT(stats.prepare_s, 0.0);
  EXPECT_GE(stats.prepare_s, stats.prepare_rays_s);
}

TEST(GraspPlanningScene, RejectsAPartMeshWithoutVolume) {
  auto s = grasp_test::MakeStageScene({});
  TriangleMesh flat_O;
  flat_O.vertices = {{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}};
  flat_O.triangles = {{0, 1, 2}};
  s->input.part_mesh_O = &flat_O;
  GraspPlanStats stats;
  auto scene = PrepareGraspPlanningScene(s->input, s->params, StageClock::now(), &stats);
  ASSERT_FALSE(scene.ok());
  EXPECT_EQ(scene.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(scene.status().message().find("the part mesh"), std::string::npos) << scene.status();
}

}  // namespace
}  // namespace binpick
