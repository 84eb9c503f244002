// The grasp planner with a suction cup (the demo vacuum gripper, data/demo/vacuum_gripper.obj and its spec): the
// cup lands on a flat face, the picked part's points under the lip are contact (not collision), a neighbour lying
// flush beside the part does not block it, and the lip must seal (GraspRejection::kNoSeal): over an edge, or
// partly on another part, it does not.

#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/grasp/grasp_planner.h"
#include "tests/engine/grasp/grasp_test_scene.h"

namespace binpick {
namespace {

using grasp_test::Box;

const TriangleMesh kFloor_W = Box({-0.15, -0.15, -0.01}, {0.15, 0.15, 0.0});
const TriangleMesh kPart_O = Box({-0.013, -0.03, 0.0}, {0.013, 0.03, 0.02});  // 26 x 60 x 20 mm
constexpr double kLipRadius = 0.008;                                          // 16 mm cup

TriangleMesh CupMesh_M() {
  std::ifstream file(std::string(BINPICK_SOURCE_DIR) + "/data/demo/vacuum_gripper.obj");
  std::stringstream data;
  data << file.rdbuf();
  auto mesh = ImportMesh(data.str(), MeshFileFormat::kObj, 1e-3);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return mesh.ok() ? *mesh : TriangleMesh{};
}

// As data/demo/vacuum_gripper.spec.json: the default 3 mm margin, the contact zone around the lip.
GripperCollisionModel Cup() {
  GripperCollisionModelParams params;
  params.contact_zones_B = {Eigen::AlignedBox3d(Eigen::Vector3d(-0.0115, -0.0115, -0.008),
                                                Eigen::Vector3d(0.0115, 0.0115, 0.004))};
  auto cup = GripperCollisionModel::Build(CupMesh_M(), Eigen::Isometry3d::Identity(), params);
  EXPECT_TRUE(cup.ok()) << cup.status();
  return std::move(*cup);
}

// A grasp on the top face at (x, y) in O, +Z_G into the part.
GraspPointModel TopAt(double x, double y) {
  GraspPointModel g;
  g.name = "top";
  g.X_OG.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  g.X_OG.translation() = Eigen::Vector3d(x, y, 0.02);
  return g;
}

struct Result {
  absl::StatusOr<GraspPlan> plan;
  int Count(GraspRejection r) const { return plan->stats.rejected_by_reason[static_cast<int>(r)]; }
};

Result Plan(const GripperCollisionModel& cup, const std::vector<TriangleMesh>& extra_W, const GraspPointModel& g,
            double lip_radius_m = kLipRadius, const Eigen::Isometry3d& X_WO = Eigen::Isometry3d::Identity()) {
  std::vector<TriangleMesh> meshes = {kFloor_W, kPart_O};
  meshes.insert(meshes.end(), extra_W.begin(), extra_W.end());
  const PointCloud cloud_W = grasp_test::RenderCloud(meshes);
  GraspPlannerInput input;
  input.instances = {{X_WO, 0.9}};
  input.part_mesh_O = &kPart_O;
  input.grasp_points = {g};
  input.X_GT = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.002));  // the cup pressed 2 mm
  input.gripper_T = &cup;
  input.cloud_W = &cloud_W;
  input.p_WS = grasp_test::kSensor_W;
  input.suction_lip_radius_m = lip_radius_m;
  return {PlanGrasps(input)};
}

TEST(SuctionGrasp, CupOnTheMiddleOfAFlatFaceSealsAndIsClear) {
  const GripperCollisionModel cup = Cup();
  Result r = Plan(cup, {}, TopAt(0.0, 0.0));
  ASSERT_TRUE(r.plan.ok()) << r.plan.status();
  ASSERT_EQ(r.plan->grasps.size(), 1u) << (r.plan->rejections.empty() ? "" : r.plan->rejections[0].detail);
  EXPECT_NEAR(r.plan->grasps[0].X_WT.translation().z(), 0.018, 1e-9);  // 2 mm into the 20 mm face
}

// Parts lying flat side by side, 1 mm apart and flush (the demo bin's nested L-joints): no finger fits between
// them, but the cup on the face is clear of the neighbour.
TEST(SuctionGrasp, AFlushNeighbourOneMillimetreAwayDoesNotBlockTheCup) {
  const GripperCollisionModel cup = Cup();
  const TriangleMesh neighbour_W = Box({0.014, -0.03, 0.0}, {0.040, 0.03, 0.02});
  Result r = Plan(cup, {neighbour_W}, TopAt(0.0, 0.0));
  ASSERT_TRUE(r.plan.ok()) << r.plan.status();
  EXPECT_EQ(r.plan->grasps.size(), 1u) << (r.plan->rejections.empty() ? "" : r.plan->rejections[0].detail);
}

// A neighbour 5 mm higher than the face, 1 mm beside the part: the cup's margin reaches it above the face plane,
// so it still counts (only what lies at or beyond the face plane is left to the seal test).
TEST(SuctionGrasp, AHigherNeighbourBesideTheLipStillCollides) {
  const GripperCollisionModel cup = Cup();
  Result r = Plan(cup, {Box({0.014, -0.03, 0.0}, {0.040, 0.03, 0.025})}, TopAt(0.004, 0.0));
  ASSERT_TRUE(r.plan.ok());
  EXPECT_TRUE(r.plan->grasps.empty());
  EXPECT_EQ(r.Count(GraspRejection::kCloudCollision), 1);
}

// The lip 4 mm over the face's edge: without the seal check the planner would accept it (nothing collides: the
// cup hangs over empty space), with it the grasp is NO_SEAL.
TEST(SuctionGrasp, ALipOverTheEdgeDoesNotSeal) {
  const GripperCollisionModel cup = Cup();
  const GraspPointModel at_edge = TopAt(0.009, 0.0);  // lip reaches x = 17 mm, the face ends at 13 mm
  Result unchecked = Plan(cup, {}, at_edge, 0.0);
  ASSERT_TRUE(unchecked.plan.ok());
  EXPECT_EQ(unchecked.plan->grasps.size(), 1u);
  Result r = Plan(cup, {}, at_edge);
  ASSERT_TRUE(r.plan.ok());
  EXPECT_TRUE(r.plan->grasps.empty());
  EXPECT_EQ(r.Count(GraspRejection::kNoSeal), 1);
  EXPECT_STREQ(GraspRejectionName(GraspRejection::kNoSeal), "NO_SEAL");
  // 2 mm inside the edge still seals.
  Result inside = Plan(cup, {}, TopAt(0.003, 0.0));
  ASSERT_TRUE(inside.plan.ok());
  EXPECT_EQ(inside.plan->grasps.size(), 1u) << (inside.plan->rejections.empty() ? "" : inside.plan->rejections[0].detail);
}

// The recognised pose 6 mm off across the face: the grasp point (from the model) puts the lip over the real
// face's edge; the observed surface says so.
TEST(SuctionGrasp, APoseErrorThatPutsTheLipOffTheFaceIsCaughtByTheCloud) {
  const GripperCollisionModel cup = Cup();
  Result r = Plan(cup, {}, TopAt(0.004, 0.0), kLipRadius, Eigen::Isometry3d(Eigen::Translation3d(0.006, 0.0, 0.0)));
  ASSERT_TRUE(r.plan.ok());
  EXPECT_TRUE(r.plan->grasps.empty());
  EXPECT_GE(r.Count(GraspRejection::kNoSeal) + r.Count(GraspRejection::kCloudCollision), 1);
}

// A thin plate lying across part of the face under the lip (5 mm above it): not a seal and not clear.
TEST(SuctionGrasp, SomethingOnTheFaceUnderTheLipBlocksTheCup) {
  const GripperCollisionModel cup = Cup();
  Result r = Plan(cup, {Box({0.004, -0.03, 0.02}, {0.03, 0.03, 0.023})}, TopAt(0.0, 0.0));
  ASSERT_TRUE(r.plan.ok());
  EXPECT_TRUE(r.plan->grasps.empty());
}

// A part tilted 20 deg (resting on its long edge): the cup on the middle of its top face seals. What counts is
// what the sensor sees through the lip (its line of sight to the face plane), not a column along the face normal:
// such a column reaches past the part's outline below the face and finds the floor there (the first version of
// the seal test rejected tilted parts in the demo bin that way).
TEST(SuctionGrasp, ACupOnATiltedFaceSeals) {
  const GripperCollisionModel cup = Cup();
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_WO.translation() = Eigen::Vector3d(0.0, 0.0, 0.03 * std::sin(20.0 * M_PI / 180.0) + 0.0005);
  TriangleMesh part_W = kPart_O;
  part_W.Transform(X_WO);
  const PointCloud cloud_W = grasp_test::RenderCloud({kFloor_W, part_W});
  GraspPlannerInput input;
  input.instances = {{X_WO, 0.9}};
  input.part_mesh_O = &kPart_O;
  input.grasp_points = {TopAt(0.0, 0.0)};
  input.X_GT = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.002));
  input.gripper_T = &cup;
  input.cloud_W = &cloud_W;
  input.p_WS = grasp_test::kSensor_W;
  input.suction_lip_radius_m = kLipRadius;
  auto plan = PlanGrasps(input);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->grasps.size(), 1u) << (plan->rejections.empty() ? "" : plan->rejections[0].detail);
}

TEST(SuctionGrasp, TestSuctionSealCountsSectorsAndLeaks) {
  const PointCloud cloud_W = grasp_test::RenderCloud({kFloor_W, kPart_O});
  auto cloud = RayCloud::Build(cloud_W, grasp_test::kSensor_W);
  ASSERT_TRUE(cloud.ok());
  ASSERT_TRUE(cloud->LabelInstances(kPart_O, {Eigen::Isometry3d::Identity()}).ok());
  const Eigen::Isometry3d X_WG = TopAt(0.0, 0.0).X_OG;
  SuctionSealResult seal = TestSuctionSeal(*cloud, X_WG, 0, kLipRadius);
  EXPECT_TRUE(seal.seals);
  EXPECT_EQ(seal.sectors_supported, 8);
  EXPECT_EQ(seal.leaks, 0);
  EXPECT_GT(seal.points, 100);
  // Another instance's points do not seal its lip.
  seal = TestSuctionSeal(*cloud, X_WG, 1, kLipRadius);
  EXPECT_FALSE(seal.seals);
  EXPECT_EQ(seal.leaks, seal.points);
}

}  // namespace
}  // namespace binpick
