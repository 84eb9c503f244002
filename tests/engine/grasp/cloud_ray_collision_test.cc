#include "engine/grasp/cloud_ray_collision.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/engine/grasp/grasp_test_scene.h"

namespace binpick {
namespace {

using grasp_test::Box;
using grasp_test::DemoGripperMesh_M;
using grasp_test::DemoGripperParams;
using grasp_test::RenderCloud;
using grasp_test::TopDownTcp;

const TriangleMesh kFloor_W = Box({-0.15, -0.15, -0.01}, {0.15, 0.15, 0.0});
// The picked part: 26 mm across the fingers, 20 mm high; the TCP goes 10 mm below its top.
const TriangleMesh kPicked_O = Box({-0.013, -0.03, 0.0}, {0.013, 0.03, 0.02});
const Eigen::Vector3d kTcp_W(0.0, 0.0, 0.01);

struct Fixture {
  GripperCollisionModel gripper;
  RayCloud cloud;
};

// Renders floor + picked part (instance 0, at the origin) + extra meshes; labels instance 0 (and extras whose
// part mesh is given) so the exclusion logic sees the real labels.
Fixture MakeScene(const std::vector<TriangleMesh>& extra_W, const GripperCollisionModelParams& params,
                  const TriangleMesh& picked_O = kPicked_O) {
  std::vector<TriangleMesh> meshes = {kFloor_W, picked_O};
  meshes.insert(meshes.end(), extra_W.begin(), extra_W.end());
  auto cloud = RayCloud::Build(RenderCloud(meshes), grasp_test::kSensor_W);
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_TRUE(cloud->LabelInstances(picked_O, {Eigen::Isometry3d::Identity()}).ok());
  auto gripper = GripperCollisionModel::Build(DemoGripperMesh_M(), Eigen::Isometry3d::Identity(), params);
  EXPECT_TRUE(gripper.ok()) << gripper.status();
  return {std::move(*gripper), std::move(*cloud)};
}

CloudRayTestOptions PickingInstance0() {
  CloudRayTestOptions options;
  options.picked_instance = 0;
  return options;
}

// The right finger spans x in [20, 30] mm, z in [10, 60] mm; a neighbour 30 mm high beside it.
TEST(CloudRayCollision, RejectsGraspWhenFingerIsOneMillimetreIntoNeighbour) {
  Fixture f = MakeScene({Box({0.029, -0.03, 0.0}, {0.06, 0.03, 0.03})}, DemoGripperParams());
  const CloudRayTestResult r = TestBodyAgainstCloud(f.gripper, f.cloud, TopDownTcp(kTcp_W), PickingInstance0());
  EXPECT_TRUE(r.collides());
  EXPECT_EQ(r.clearance_m, 0.0);
}

TEST(CloudRayCollision, AcceptsGraspWhenFingerIsOneMillimetreClearOfNeighbour) {
  Fixture f = MakeScene({Box({0.031, -0.03, 0.0}, {0.06, 0.03, 0.03})}, DemoGripperParams());
  CloudRayTestOptions options = PickingInstance0();
  options.stop_at_first_hit = false;
  const CloudRayTestResult r = TestBodyAgainstCloud(f.gripper, f.cloud, TopDownTcp(kTcp_W), options);
  EXPECT_FALSE(r.collides()) << r.hits << " hits";
  // The neighbour is 1 mm away: inside the first clearance shell (0.5 + 5 mm), so the bound is 0.
  EXPECT_EQ(r.clearance_m, 0.0);
}

TEST(CloudRayCollision, ReportsClearanceLevelWhenNeighbourIsTenMillimetresAway) {
  Fixture f = MakeScene({Box({0.040, -0.03, 0.0}, {0.07, 0.03, 0.03})}, DemoGripperParams());
  const CloudRayTestResult r = TestBodyAgainstCloud(f.gripper, f.cloud, TopDownTcp(kTcp_W), PickingInstance0());
  EXPECT_FALSE(r.collides());
  EXPECT_DOUBLE_EQ(r.clearance_m, 0.005);  // beyond the 5 mm shell, inside the 15 mm one
}

// A part exactly as wide as the finger gap: its top edges lie inside the (inflated) fingers.
TEST(CloudRayCollision, PickedPartsOwnPointsInContactZoneDoNotBlock) {
  const TriangleMesh wide_O = Box({-0.0199, -0.03, 0.0}, {0.0199, 0.03, 0.02});
  Fixture f = MakeScene({}, DemoGripperParams(0.001), wide_O);
  CloudRayTestOptions options = PickingInstance0();
  const CloudRayTestResult as_picked = TestBodyAgainstCloud(f.gripper, f.cloud, TopDownTcp(kTcp_W), options);
  EXPECT_FALSE(as_picked.collides());
  EXPECT_GT(as_picked.points_excluded, 100);
  // The same points as a neighbour's (not the instance being picked) do block.
  options.picked_instance = -1;
  EXPECT_TRUE(TestBodyAgainstCloud(f.gripper, f.cloud, TopDownTcp(kTcp_W), options).collides());
  // And the picked part's points outside the contact zone count: a part too wide for the gripper blocks.
  const TriangleMesh too_wide_O = Box({-0.025, -0.03, 0.0}, {0.025, 0.03, 0.02});
  Fixture g = MakeScene({}, DemoGripperParams(0.001), too_wide_O);
  EXPECT_TRUE(TestBodyAgainstCloud(g.gripper, g.cloud, TopDownTcp(kTcp_W), PickingInstance0()).collides());
}

// A plate 20 mm above the gripper hides the space where the right finger goes: unknown space blocks.
TEST(CloudRayCollision, RejectsGripperUnderOverhangAsUnknownSpace) {
  const TriangleMesh plate_W = Box({0.015, -0.05, 0.10}, {0.08, 0.05, 0.105});
  Fixture f = MakeScene({plate_W}, DemoGripperParams());
  const Eigen::Isometry3d X_WT = TopDownTcp(kTcp_W);
  // The gripper (top at z = 80 mm) does not touch the plate (z >= 100 mm) ...
  EXPECT_LT((X_WT * f.gripper.collision_bounds_B().corner(Eigen::AlignedBox3d::BottomLeftFloor)).z(), 0.1);
  EXPECT_LT(f.gripper.collision_bounds_B().sizes().z(), 0.09);
  // ... but the space under it is unknown.
  EXPECT_TRUE(TestBodyAgainstCloud(f.gripper, f.cloud, X_WT, PickingInstance0()).collides());
  // Without the plate the same grasp is clear.
  Fixture open = MakeScene({}, DemoGripperParams());
  EXPECT_FALSE(TestBodyAgainstCloud(open.gripper, open.cloud, X_WT, PickingInstance0()).collides());
}

TEST(CloudRayCollision, CullingModesGiveTheSameAnswer) {
  Fixture f = MakeScene({Box({0.029, -0.03, 0.0}, {0.06, 0.03, 0.03}), Box({-0.07, -0.03, 0.0}, {-0.045, 0.03, 0.05})},
                        DemoGripperParams());
  for (double dx : {-0.02, -0.01, 0.0, 0.003, 0.01}) {
    const Eigen::Isometry3d X_WT = TopDownTcp(kTcp_W + Eigen::Vector3d(dx, 0.0, 0.0));
    int hits[4];
    double clearance[4];
    int k = 0;
    for (RayCulling culling : {RayCulling::kNone, RayCulling::kBounds, RayCulling::kAngularIndexBounds,
                               RayCulling::kComponentBounds}) {
      CloudRayTestOptions options = PickingInstance0();
      options.stop_at_first_hit = false;
      options.culling = culling;
      const CloudRayTestResult r = TestBodyAgainstCloud(f.gripper, f.cloud, X_WT, options);
      hits[k] = r.hits;
      clearance[k++] = r.clearance_m;
    }
    EXPECT_EQ(hits[0], hits[1]) << dx;
    EXPECT_EQ(hits[0], hits[2]) << dx;
    EXPECT_EQ(clearance[0], clearance[2]) << dx;
    EXPECT_EQ(hits[0], hits[3]) << dx;
    EXPECT_EQ(clearance[0], clearance[3]) << dx;
  }
}

// Per-component culling against casting every ray, over many poses (tilted, turned, in and out of the clutter),
// for the grasp (contact zones), the approach and the retreat (all of the picked part's points excluded), with
// and without clearance shells.
TEST(CloudRayCollision, ComponentCullingMatchesCastingEveryRay) {
  Fixture f = MakeScene({Box({0.029, -0.03, 0.0}, {0.06, 0.03, 0.03}), Box({-0.07, -0.05, 0.0}, {-0.035, 0.02, 0.05}),
                         Box({-0.02, 0.04, 0.0}, {0.03, 0.07, 0.07})},
                        DemoGripperParams());
  int tested = 0, colliding = 0, finite_clearance = 0;
  for (double dx = -0.04; dx <= 0.04; dx += 0.01) {
    for (double dz : {-0.005, 0.01, 0.03}) {
      for (double yaw : {0.0, 0.4, 1.3}) {
        for (double tilt : {0.0, 0.35, 0.8}) {
          const Eigen::Isometry3d X_WT = TopDownTcp(kTcp_W + Eigen::Vector3d(dx, 0.3 * dx, dz)) *
                                         Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                         Eigen::AngleAxisd(tilt, Eigen::Vector3d(1, 1, 0).normalized());
          for (int mode = 0; mode < 3; ++mode) {
            CloudRayTestOptions options = PickingInstance0();
            options.stop_at_first_hit = false;
            options.measure_clearance = mode == 0;
            options.exclude_all_picked = mode == 2;
            options.culling = RayCulling::kNone;
            const CloudRayTestResult all = TestBodyAgainstCloud(f.gripper, f.cloud, X_WT, options);
            options.culling = RayCulling::kComponentBounds;
            const CloudRayTestResult fast = TestBodyAgainstCloud(f.gripper, f.cloud, X_WT, options);
            EXPECT_EQ(all.hits, fast.hits) << dx << " " << dz << " " << yaw << " " << tilt << " mode " << mode;
            EXPECT_EQ(all.clearance_m, fast.clearance_m) << dx << " " << dz << " " << yaw << " " << tilt;
            EXPECT_LE(fast.rays_cast, all.rays_cast);
            ++tested;
            colliding += all.collides();
            finite_clearance += std::isfinite(all.clearance_m) && !all.collides();
          }
        }
      }
    }
  }
  // The poses cover both answers and every clearance bound.
  EXPECT_GT(colliding, tested / 10);
  EXPECT_LT(colliding, tested * 9 / 10);
  EXPECT_GT(finite_clearance, 5);
}

TEST(CloudRayCollision, AngularIndexNeverDropsAReachingRay) {
  Fixture f = MakeScene({Box({0.03, -0.03, 0.0}, {0.06, 0.03, 0.05})}, DemoGripperParams());
  const Eigen::AlignedBox3d box_K(Eigen::Vector3d(-0.01, -0.02, -0.03), Eigen::Vector3d(0.02, 0.01, 0.0));
  const Eigen::Isometry3d X_WK = TopDownTcp({0.02, 0.01, 0.04}, 0.3);
  std::vector<int32_t> indices;
  f.cloud.PointsWhoseRaysMayReach(box_K, X_WK, &indices);
  std::vector<bool> returned(f.cloud.size(), false);
  for (int32_t i : indices) returned[i] = true;
  const Eigen::Isometry3d X_KW = X_WK.inverse();
  int reaching = 0;
  for (int32_t i = 0; i < static_cast<int32_t>(f.cloud.size()); ++i) {
    // Brute force: sample the ray densely.
    bool reaches = false;
    for (double t = 0.0; t < 0.3 && !reaches; t += 0.0002) {
      reaches = box_K.contains(X_KW * (f.cloud.point_W(i) + t * f.cloud.direction_W(i)).cast<double>());
    }
    if (reaches) {
      ++reaching;
      EXPECT_TRUE(returned[i]) << i;
    }
  }
  EXPECT_GT(reaching, 100);
  EXPECT_LT(indices.size(), f.cloud.size() / 4);
}

TEST(CloudRayCollision, CellSkippingQueryReturnsTheSamePoints) {
  Fixture f = MakeScene({Box({0.03, -0.03, 0.0}, {0.06, 0.03, 0.05})}, DemoGripperParams());
  for (double z : {0.0, 0.02, 0.06}) {
    const Eigen::AlignedBox3f box_K(Eigen::Vector3f(-0.01f, -0.02f, -0.03f), Eigen::Vector3f(0.02f, 0.01f, 0.0f));
    const Eigen::Isometry3d X_WK = TopDownTcp({0.02, 0.01, z}, 0.3);
    std::vector<int32_t> all, skipping;
    f.cloud.PointsWhoseRaysMayReach(box_K.cast<double>(), X_WK, &all);
    f.cloud.AppendPointsWhoseRaysMayReach(box_K, X_WK, &skipping);
    EXPECT_EQ(all, skipping) << z;
  }
}

TEST(CloudRayCollision, FillsDropoutsConservatively) {
  PointCloud cloud = RenderCloud({kFloor_W, Box({0.03, -0.03, 0.0}, {0.06, 0.03, 0.03})}, 40, 400.0);
  const size_t missing = 20 * 40 + 30;  // a pixel on the box top
  ASSERT_TRUE(cloud.points[missing].allFinite());
  const Eigen::Vector3f original = cloud.points[missing];
  cloud.points[missing] = Eigen::Vector3f::Constant(NAN);
  auto rays = RayCloud::Build(cloud, grasp_test::kSensor_W);
  ASSERT_TRUE(rays.ok());
  EXPECT_EQ(rays->num_filled_points(), 1);
  EXPECT_EQ(rays->size(), cloud.size());
  // The filled ray runs along the missing pixel's direction and starts no farther than its neighbours' surface.
  const Eigen::Vector3f d = (original - grasp_test::kSensor_W.cast<float>()).normalized();
  int32_t best = 0;
  for (int32_t i = 0; i < static_cast<int32_t>(rays->size()); ++i) {
    if (rays->direction_W(i).dot(d) > rays->direction_W(best).dot(d)) best = i;
  }
  EXPECT_GT(rays->direction_W(best).dot(d), 1.0f - 1e-6f);
  EXPECT_LE(rays->range_m(best), (original - grasp_test::kSensor_W.cast<float>()).norm() + 1e-5f);
}

TEST(CloudRayCollision, RejectsBadInput) {
  PointCloud cloud;
  cloud.points = {Eigen::Vector3f(0, 0, 1)};
  EXPECT_FALSE(RayCloud::Build(cloud, Eigen::Vector3d(0, 0, 1)).ok());           // point at the sensor
  EXPECT_FALSE(RayCloud::Build(cloud, Eigen::Vector3d(NAN, 0, 1)).ok());
  auto ok = RayCloud::Build(cloud, Eigen::Vector3d(0, 0, 2));
  ASSERT_TRUE(ok.ok());
  EXPECT_FALSE(ok->LabelInstances(TriangleMesh{}, {}).ok());
}

}  // namespace
}  // namespace binpick
