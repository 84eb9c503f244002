#pragma once
// A prepared planning scene for the grasp stage tests: the part of grasp_planner_test (a 26 x 60 x 20 mm box at
// the origin on a floor) with one top grasp, the demo gripper, optional extra boxes seen in the cloud and an
// optional bin mesh; everything the stages borrow is owned here.

#include <memory>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "engine/common/stopwatch.h"
#include "engine/grasp/grasp_candidate_set.h"
#include "engine/grasp/grasp_planning_scene.h"
#include "tests/engine/grasp/grasp_test_scene.h"

namespace binpick::grasp_test {

struct StageScene {
  explicit StageScene(GripperCollisionModel gripper_T) : gripper(std::move(gripper_T)) {}
  TriangleMesh part_O = Box({-0.013, -0.03, 0.0}, {0.013, 0.03, 0.02});
  TriangleMesh bin_W;
  GripperCollisionModel gripper;
  PointCloud cloud_W;
  GraspPlannerInput input;
  GraspPlannerParams params;
  std::unique_ptr<GraspPlanningScene> scene;
  GraspCandidateSet candidates;
};

// The top grasp of the part: +Z_G down into the part, G on the top face, the TCP 10 mm deep.
inline GraspPointModel TopGraspOfTheTestPart() {
  GraspPointModel g;
  g.X_OG.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  g.X_OG.translation() = Eigen::Vector3d(0.0, 0.0, 0.02);
  return g;
}

inline std::unique_ptr<StageScene> MakeStageScene(const std::vector<TriangleMesh>& seen_extra_W,
                                                  const TriangleMesh* bin_W = nullptr) {
  auto gripper = GripperCollisionModel::Build(DemoGripperMesh_M(), Eigen::Isometry3d::Identity(), DemoGripperParams());
  EXPECT_TRUE(gripper.ok()) << gripper.status();
  auto s = std::make_unique<StageScene>(std::move(*gripper));
  std::vector<TriangleMesh> meshes = {Box({-0.15, -0.15, -0.01}, {0.15, 0.15, 0.0}), s->part_O};
  meshes.insert(meshes.end(), seen_extra_W.begin(), seen_extra_W.end());
  s->cloud_W = RenderCloud(meshes);
  s->input.instances = {{Eigen::Isometry3d::Identity(), 0.9}};
  s->input.part_mesh_O = &s->part_O;
  s->input.grasp_points = {TopGraspOfTheTestPart()};
  s->input.X_GT = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.01));
  s->input.gripper_T = &s->gripper;
  s->input.cloud_W = &s->cloud_W;
  s->input.p_WS = kSensor_W;
  if (bin_W != nullptr) {
    s->bin_W = *bin_W;
    s->input.bin_mesh_W = &s->bin_W;
  }
  GraspPlanStats stats;
  auto scene = PrepareGraspPlanningScene(s->input, s->params, StageClock::now(), &stats);
  EXPECT_TRUE(scene.ok()) << scene.status();
  s->scene = std::make_unique<GraspPlanningScene>(*std::move(scene));
  s->candidates = EnumerateGraspCandidates(s->input.instances, s->input.grasp_points, s->input.X_GT,
                                           -s->input.down_W, 0);
  return s;
}

}  // namespace binpick::grasp_test
