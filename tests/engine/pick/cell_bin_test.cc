// CellBin (engine/pick/cell_bin.h): the search region, the bin's planes and its mesh for the demo bin seen by the
// synthetic sensor 1 m above its floor.
#include "engine/pick/cell_bin.h"

#include <gtest/gtest.h>

#include "engine/sim/synthetic_bin.h"

namespace binpick {
namespace {

const Eigen::Vector3d kSize_m(0.40, 0.30, 0.20);

CellBin DemoBin(const Eigen::Isometry3d& X_WB) { return CellBin(X_WB, kSize_m, 0.01); }

TEST(CellBin, RoiCoversTheInsideFromBelowTheFloorToHalfAPartAboveTheWalls) {
  const Eigen::Isometry3d X_WB(Eigen::Translation3d(0.5, -0.2, 0.1));
  const Eigen::Isometry3d X_WS = DefaultBinSensorPose(X_WB);
  const double diameter_m = 0.08;
  const Eigen::AlignedBox3d roi_S = DemoBin(X_WB).Roi_S(X_WS, diameter_m);
  const Eigen::Isometry3d X_SB = X_WS.inverse() * X_WB;
  EXPECT_TRUE(roi_S.contains(X_SB * Eigen::Vector3d(0.199, 0.149, 0.0)));            // a floor corner
  EXPECT_TRUE(roi_S.contains(X_SB * Eigen::Vector3d(0.0, 0.0, 0.20 + 0.039)));       // on top of a full bin
  EXPECT_FALSE(roi_S.contains(X_SB * Eigen::Vector3d(0.0, 0.0, 0.20 + 0.041)));      // beyond half a diameter
  EXPECT_FALSE(roi_S.contains(X_SB * Eigen::Vector3d(0.0, 0.0, -0.006)));            // under the floor
  EXPECT_FALSE(roi_S.contains(X_SB * Eigen::Vector3d(0.201, 0.0, 0.1)));             // in the wall
}

TEST(CellBin, PlanesAreTheFloorAndFourWallsFacingIntoTheBin) {
  const Eigen::Isometry3d X_WB(Eigen::Translation3d(0.5, -0.2, 0.1));
  const Eigen::Isometry3d X_WS = DefaultBinSensorPose(X_WB);
  const std::vector<Eigen::Hyperplane<double, 3>> planes_S = DemoBin(X_WB).Planes_S(X_WS);
  ASSERT_EQ(planes_S.size(), 5u);
  const Eigen::Vector3d p_S = X_WS.inverse() * X_WB * Eigen::Vector3d(0.05, -0.05, 0.1);  // inside
  for (const Eigen::Hyperplane<double, 3>& plane : planes_S) EXPECT_GT(plane.signedDistance(p_S), 0.0);
}

TEST(CellBin, MeshIsTheBinPlacedAtItsPoseInWorld) {
  const Eigen::Isometry3d X_WB(Eigen::Translation3d(0.5, -0.2, 0.1));
  const Eigen::AlignedBox3d bounds_W = DemoBin(X_WB).Mesh_W().Bounds();
  EXPECT_NEAR(bounds_W.max().z(), 0.1 + 0.20, 1e-9);                 // the walls' top
  EXPECT_NEAR(bounds_W.min().x(), 0.5 - 0.20 - 0.01, 1e-9);          // outside of a wall
  EXPECT_NEAR(bounds_W.center().y(), -0.2, 1e-9);
}

}  // namespace
}  // namespace binpick
