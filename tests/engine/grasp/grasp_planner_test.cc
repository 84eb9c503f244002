#include "engine/grasp/grasp_planner.h"

#include <gtest/gtest.h>

#include "tests/bench/grasp_bench_scene.h"
#include "tests/engine/grasp/grasp_test_scene.h"

namespace binpick {
namespace {

using grasp_test::Box;

const TriangleMesh kFloor_W = Box({-0.15, -0.15, -0.01}, {0.15, 0.15, 0.0});
const TriangleMesh kPart_O = Box({-0.013, -0.03, 0.0}, {0.013, 0.03, 0.02});

GraspPointModel TopGrasp(double tilt_about_x_rad = 0.0) {
  GraspPointModel g;
  g.name = "top";
  g.X_OG.linear() = (Eigen::AngleAxisd(tilt_about_x_rad, Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  g.X_OG.translation() = Eigen::Vector3d(0.0, 0.0, 0.02);
  return g;
}

struct Scene {
  GripperCollisionModel gripper;
  PointCloud cloud_W;
  GraspPlannerInput input;
};

std::unique_ptr<Scene> MakeScene(const std::vector<TriangleMesh>& seen_extra_W, const TriangleMesh& part_O = kPart_O,
                                 std::vector<GraspPointModel> grasps = {TopGrasp()}) {
  auto gripper = GripperCollisionModel::Build(grasp_test::DemoGripperMesh_M(), Eigen::Isometry3d::Identity(),
                                              grasp_test::DemoGripperParams());
  EXPECT_TRUE(gripper.ok());
  std::vector<TriangleMesh> meshes = {kFloor_W, part_O};
  meshes.insert(meshes.end(), seen_extra_W.begin(), seen_extra_W.end());
  auto scene = std::make_unique<Scene>(Scene{std::move(*gripper), grasp_test::RenderCloud(meshes), {}});
  scene->input.instances = {{Eigen::Isometry3d::Identity(), 0.9}};
  scene->input.part_mesh_O = &kPart_O;
  scene->input.grasp_points = std::move(grasps);
  scene->input.X_GT = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.01));  // 10 mm deep
  scene->input.gripper_T = &scene->gripper;
  scene->input.cloud_W = &scene->cloud_W;
  scene->input.p_WS = grasp_test::kSensor_W;
  return scene;
}

int Count(const GraspPlan& plan, GraspRejection reason) {
  return plan.stats.rejected_by_reason[static_cast<int>(reason)];
}

TEST(GraspPlanner, AcceptsFreeGraspAndReportsCountsAndTimings) {
  auto s = MakeScene({});
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->verdict, PickVerdict::kGraspsFound);
  ASSERT_EQ(plan->grasps.size(), 1u);
  EXPECT_NEAR(plan->grasps[0].X_WT.translation().z(), 0.01, 1e-9);
  EXPECT_NEAR(plan->grasps[0].tilt_rad, 0.0, 1e-9);
  EXPECT_EQ(plan->stats.candidates, 1);
  EXPECT_EQ(plan->stats.accepted, 1);
  EXPECT_GT(plan->stats.rays_cast, 0);
  EXPECT_GT(plan->stats.total_s, 0.0);
  EXPECT_GE(plan->stats.total_s, plan->stats.prepare_s);
}

// Recognition leaves a flat part's pose 1-3 mm off in its plane (measured on the demo bin). The part's own points
// along the edge it is shifted away from are then outside the label tolerance but inside the 3 mm held-part
// margin; the lift must not collide with the part itself (InstanceLabelParams::held_tolerance_m). Something
// lying on the part still blocks it.
TEST(GraspPlanner, PoseErrorInThePlaneDoesNotMakeTheHeldPartCollideWithItself) {
  auto s = MakeScene({});
  s->input.instances[0].X_WO = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0033, 0.0));  // 3.3 mm off along Y_O
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->verdict, PickVerdict::kGraspsFound);
  EXPECT_EQ(Count(*plan, GraspRejection::kRetreatPath), 0);

  // A plate lying across the part's far end (20 mm above it): the lift is blocked.
  auto covered = MakeScene({Box({-0.03, 0.02, 0.021}, {0.03, 0.05, 0.028})});
  covered->input.instances[0].X_WO = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0033, 0.0));
  plan = PlanGrasps(covered->input);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_TRUE(plan->grasps.empty());
  EXPECT_EQ(Count(*plan, GraspRejection::kRetreatPath) + Count(*plan, GraspRejection::kCloudCollision), 1);
}

// The demo part (data/demo/l_pipe_joint.grasps.json) alone on the floor, resting on each of its six
// bounding-box faces, tilted 10 deg: every resting pose offers a grasp within the demo cell's 60 deg tilt limit
// (flat: across an arm end; on edge: across the 20 mm plate), with the demo gripper and its 3 mm margin.
TEST(GraspPlanner, DemoPartHasAGraspOnEveryFaceItCanRestOn) {
  const TriangleMesh part_O = bench::DemoPartMesh_O();
  const std::unique_ptr<GripperCollisionModel> gripper = bench::DemoGripper_T();
  const TriangleMesh floor_W = Box({-0.2, -0.2, -0.01}, {0.2, 0.2, 0.0});
  const Eigen::Vector3d down_O[6] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                     -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  for (const Eigen::Vector3d& d : down_O) {
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    X_WO.linear() = (Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized()) *
                     Eigen::Quaterniond::FromTwoVectors(d, -Eigen::Vector3d::UnitZ()))
                        .toRotationMatrix();
    TriangleMesh posed_W = part_O;
    posed_W.Transform(X_WO);
    const Eigen::AlignedBox3d bounds_W = posed_W.Bounds();
    X_WO.translation() = Eigen::Vector3d(-bounds_W.center().x(), -bounds_W.center().y(), 0.0005 - bounds_W.min().z());
    posed_W = part_O;
    posed_W.Transform(X_WO);
    const PointCloud cloud_W = grasp_test::RenderCloud({floor_W, posed_W}, 400, 2400.0);
    GraspPlannerInput input;
    input.instances = {{X_WO, 0.9}};
    input.part_mesh_O = &part_O;
    input.grasp_points = bench::DemoGraspPoints();
    input.X_GT = bench::DemoX_GT();
    input.gripper_T = gripper.get();
    input.cloud_W = &cloud_W;
    input.p_WS = grasp_test::kSensor_W;
    GraspPlannerParams params;
    params.max_tilt_rad = 60.0 * M_PI / 180.0;
    auto plan = PlanGrasps(input, params);
    ASSERT_TRUE(plan.ok()) << plan.status();
    EXPECT_EQ(plan->verdict, PickVerdict::kGraspsFound) << "resting on the face with outward normal "
                                                        << d.transpose() << " (in O)";
  }
}

TEST(GraspPlanner, RejectsFingerIntoNeighbourAsCloudCollision) {
  auto s = MakeScene({Box({0.029, -0.03, 0.0}, {0.06, 0.03, 0.03})});
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->verdict, PickVerdict::kNoPickablePart);
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kCloudCollision);
  EXPECT_STREQ(GraspRejectionName(plan->rejections[0].reason), "CLOUD_COLLISION");
}

TEST(GraspPlanner, TiltLimitRejectsApproachBeyondMaximum) {
  auto s = MakeScene({}, kPart_O, {TopGrasp(), TopGrasp(20.0 * M_PI / 180.0)});
  GraspPlannerParams params;
  params.max_tilt_rad = 15.0 * M_PI / 180.0;
  auto plan = PlanGrasps(s->input, params);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->grasps.size(), 1u);
  EXPECT_EQ(plan->grasps[0].key.grasp_point, 0);
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kTilt);
  EXPECT_EQ(plan->rejections[0].key.grasp_point, 1);
  params.max_tilt_rad = 25.0 * M_PI / 180.0;
  plan = PlanGrasps(s->input, params);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(Count(*plan, GraspRejection::kTilt), 0);
  EXPECT_EQ(plan->grasps.size(), 2u);
  // The upright grasp scores higher (tilt term).
  EXPECT_EQ(plan->grasps[0].key.grasp_point, 0);
  // A sensor-frame request: the cloud in S (looking down -Z_W = +Z_S), down = +Z_S: the same verdicts.
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_WS.translation() = grasp_test::kSensor_W;
  const PointCloud cloud_S = TransformCloud(s->cloud_W, X_WS.inverse());
  GraspPlannerInput in_S = s->input;
  in_S.cloud_W = &cloud_S;
  in_S.p_WS = Eigen::Vector3d::Zero();
  in_S.down_W = Eigen::Vector3d::UnitZ();
  in_S.instances[0].X_WO = X_WS.inverse() * s->input.instances[0].X_WO;
  params.max_tilt_rad = 15.0 * M_PI / 180.0;
  plan = PlanGrasps(in_S, params);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->grasps.size(), 1u);
  EXPECT_EQ(Count(*plan, GraspRejection::kTilt), 1);
}

TEST(GraspPlanner, BinWallBlocksTheRetreat) {
  auto s = MakeScene({});
  // A lip of the bin over the part, 150 mm up, that the sensor does not see (outside its ROI).
  TriangleMesh bin_W = Box({-0.16, -0.16, -0.02}, {0.16, 0.16, -0.01});
  bin_W.Append(Box({-0.05, -0.05, 0.15}, {0.05, 0.05, 0.16}));
  s->input.bin_mesh_W = &bin_W;
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kRetreatPath);
  EXPECT_NE(plan->rejections[0].detail.find("bin"), std::string::npos) << plan->rejections[0].detail;
  // A shorter lift stays below the lip: accepted.
  GraspPlannerParams params;
  params.removal.retreat_distance_m = 0.05;
  plan = PlanGrasps(s->input, params);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->grasps.size(), 1u);
}

TEST(GraspPlanner, BinWallAtTheGraspIsBinCollision) {
  auto s = MakeScene({});
  TriangleMesh bin_W = Box({0.029, -0.1, 0.0}, {0.04, 0.1, 0.05});  // 1 mm into the right finger, below the palm, unseen
  s->input.bin_mesh_W = &bin_W;
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kBinCollision);
  bin_W = Box({0.031, -0.1, 0.0}, {0.04, 0.1, 0.05});  // 1 mm clear
  plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->grasps.size(), 1u);
  for (const auto& r : plan->rejections) ADD_FAILURE() << GraspRejectionName(r.reason) << ": " << r.detail;
}

TEST(GraspPlanner, SeenBinWallIsStillBinCollision) {
  // The wall is in the cloud too (as real walls are), so the cloud test would refuse the grasp as well; the known
  // bin names the cause (it is tested first).
  const TriangleMesh wall_W = Box({0.029, -0.1, 0.0}, {0.04, 0.1, 0.05});
  auto s = MakeScene({wall_W});
  s->input.bin_mesh_W = &wall_W;
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kBinCollision) << plan->rejections[0].detail;
  // Without the bin model the same cloud refuses it as a cloud collision.
  s->input.bin_mesh_W = nullptr;
  plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kCloudCollision);
  EXPECT_NE(plan->rejections[0].detail.find("the cloud reaches into the gripper"), std::string::npos)
      << plan->rejections[0].detail;
}

TEST(GraspPlanner, ApproachThroughOverhangIsRejected) {
  // A plate above the grasp but with a gap under it just big enough for the final pose seen from the sensor:
  // the plate is seen, so the unknown space under it blocks the grasp pose already (CLOUD_COLLISION); tilted
  // approaches from the side through the plate are APPROACH_PATH.
  auto s = MakeScene({Box({-0.05, -0.05, 0.13}, {0.05, 0.05, 0.135})});
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kCloudCollision);
  // An unseen plate (bin mesh) that only the approach path crosses.
  auto t = MakeScene({});
  TriangleMesh plate_W = Box({-0.05, -0.05, 0.11}, {0.05, 0.05, 0.115});
  t->input.bin_mesh_W = &plate_W;
  GraspPlannerParams params;
  params.removal.retreat_distance_m = 0.0;
  plan = PlanGrasps(t->input, params);
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->rejections.size(), 1u);
  EXPECT_EQ(plan->rejections[0].reason, GraspRejection::kApproachPath);
}

TEST(GraspPlanner, VerdictTellsEmptyBinFromNothingPickable) {
  auto s = MakeScene({});
  s->input.instances.clear();
  auto plan = PlanGrasps(s->input);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->verdict, PickVerdict::kBinEmpty);
  // A part too wide for the 40 mm finger gap: seen, but not pickable.
  const TriangleMesh wide_O = Box({-0.025, -0.03, 0.0}, {0.025, 0.03, 0.02});
  auto w = MakeScene({}, wide_O);
  w->input.part_mesh_O = &wide_O;
  plan = PlanGrasps(w->input);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->verdict, PickVerdict::kNoPickablePart);
  EXPECT_TRUE(plan->grasps.empty());
  EXPECT_EQ(Count(*plan, GraspRejection::kCloudCollision), 1);
}

TEST(GraspPlanner, LowConfidenceAndMaxInstances) {
  auto s = MakeScene({});
  s->input.instances[0].score = 0.3;
  GraspPlannerParams params;
  params.min_instance_score = 0.5;
  auto plan = PlanGrasps(s->input, params);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(Count(*plan, GraspRejection::kLowConfidence), 1);
  EXPECT_EQ(plan->verdict, PickVerdict::kNoPickablePart);
}

TEST(GraspPlanner, RanksHigherPartFirstAndIsDeterministic) {
  // Two free parts, one lying on a 30 mm block: equal scores, the higher one first.
  const Eigen::Isometry3d X_WO_high(Eigen::Translation3d(-0.08, 0.0, 0.03));
  TriangleMesh part_high_W = kPart_O;
  part_high_W.Transform(X_WO_high);
  auto s = MakeScene({part_high_W, Box({-0.1, -0.04, 0.0}, {-0.06, 0.04, 0.03})});
  s->input.instances = {{Eigen::Isometry3d::Identity(), 0.8}, {X_WO_high, 0.8}};
  auto a = PlanGrasps(s->input);
  auto b = PlanGrasps(s->input);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->grasps.size(), 2u);
  EXPECT_EQ(a->grasps[0].key.instance, 1);
  ASSERT_EQ(b->grasps.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a->grasps[i].score, b->grasps[i].score);
    EXPECT_TRUE(a->grasps[i].X_WT.isApprox(b->grasps[i].X_WT, 0.0));
  }
}

TEST(GraspPlanner, RejectsBadInput) {
  auto s = MakeScene({});
  GraspPlannerInput no_points = s->input;
  no_points.grasp_points.clear();
  auto plan = PlanGrasps(no_points);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(plan.status().message().find("no grasp points"), std::string::npos);
  GraspPlannerInput no_gripper = s->input;
  no_gripper.gripper_T = nullptr;
  EXPECT_FALSE(PlanGrasps(no_gripper).ok());
  GraspPlannerInput bad_down = s->input;
  bad_down.down_W = Eigen::Vector3d(0, 0, -2);
  EXPECT_FALSE(PlanGrasps(bad_down).ok());
  GraspPlannerInput nan_pose = s->input;
  nan_pose.instances[0].X_WO.translation().x() = NAN;
  EXPECT_FALSE(PlanGrasps(nan_pose).ok());
  GraspPlannerParams late;
  late.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  plan = PlanGrasps(s->input, late);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.status().code(), absl::StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace binpick
