#include "engine/recognition3d/bin_planes.h"

#include <cmath>

#include <gtest/gtest.h>

namespace binpick {
namespace {

// Five planes with unit normals into the bin; a point inside is in front of all, one outside a wall or under the
// floor behind one.
TEST(BinPlanes, PointIntoTheBin) {
  Eigen::Isometry3d X_SB = Eigen::Isometry3d::Identity();
  X_SB.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // sensor looking down
  X_SB.translation() = Eigen::Vector3d(0.01, -0.02, 1.0);
  const auto planes = BinPlanes_S(X_SB, Eigen::Vector3d(0.4, 0.3, 0.2));
  ASSERT_EQ(planes.size(), 5u);
  const auto behind_any = [&](const Eigen::Vector3d& p_B) {
    int behind = 0;
    for (const auto& plane : planes) behind += plane.signedDistance(X_SB * p_B) < 0.0;
    return behind;
  };
  EXPECT_EQ(behind_any(Eigen::Vector3d(0.0, 0.0, 0.05)), 0);
  EXPECT_NEAR(planes[0].signedDistance(X_SB * Eigen::Vector3d(0.1, 0.1, 0.05)), 0.05, 1e-12);  // floor first
  EXPECT_EQ(behind_any(Eigen::Vector3d(0.0, 0.0, -0.01)), 1);
  EXPECT_EQ(behind_any(Eigen::Vector3d(0.21, 0.0, 0.05)), 1);
  EXPECT_EQ(behind_any(Eigen::Vector3d(0.0, -0.16, 0.05)), 1);
  for (const auto& plane : planes) EXPECT_NEAR(plane.normal().norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace binpick
