// PlanarPose (engine/pick/planar_pose.h): a flat part's X_WO on the belt plane.
#include "engine/pick/planar_pose.h"

#include <gtest/gtest.h>

#include "engine/geometry/angles.h"

namespace binpick {
namespace {

TEST(PlanarPose, LiesOnThePlaneYawedAboutWorldZ) {
  const Eigen::Isometry3d X_WO = PlanarPose({0.3, -0.1, 0.5 * kPi}, 0.02, false);
  EXPECT_TRUE(X_WO.translation().isApprox(Eigen::Vector3d(0.3, -0.1, 0.02)));
  EXPECT_TRUE((X_WO.rotation() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));  // +X_O
  EXPECT_TRUE((X_WO.rotation() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));  // up
}

TEST(PlanarPose, MirroredIsTurnedOverAboutThePartsX) {
  const Eigen::Isometry3d X_WO = PlanarPose({0.0, 0.0, 0.5 * kPi}, 0.0, true);
  EXPECT_TRUE((X_WO.rotation() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((X_WO.rotation() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
}

}  // namespace
}  // namespace binpick
