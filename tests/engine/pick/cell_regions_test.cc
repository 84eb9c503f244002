// Cell regions (engine/pick/cell_regions.h): the per-area grid rectangle and the drift check's volume.
#include "engine/pick/cell_regions.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

const CellBin kBin(Eigen::Isometry3d(Eigen::Translation3d(0.5, -0.2, 0.1)), Eigen::Vector3d(0.40, 0.30, 0.20), 0.01);

TEST(CellRegions, PerAreaGridCoversTheBinFloorElseThePatternPoints) {
  const std::vector<Eigen::Vector3d> points_W = {{0.0, 0.0, 0.0}, {0.1, 0.3, 0.05}};
  const Eigen::AlignedBox2d floor_W = PerAreaGridRectangle_W(kBin, points_W);
  EXPECT_TRUE(floor_W.min().isApprox(Eigen::Vector2d(0.3, -0.35)));
  EXPECT_TRUE(floor_W.max().isApprox(Eigen::Vector2d(0.7, -0.05)));
  const Eigen::AlignedBox2d points_box_W = PerAreaGridRectangle_W(std::nullopt, points_W);
  EXPECT_TRUE(points_box_W.max().isApprox(Eigen::Vector2d(0.1, 0.3)));
  EXPECT_TRUE(PerAreaGridRectangle_W(std::nullopt, {}).isEmpty());
}

TEST(CellRegions, DriftVolumeIsTheBinInsideElseAMetreCubeBelowTheSensor) {
  const WorkingVolume in_bin = DriftWorkingVolume(kBin, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(in_bin.X_WB.isApprox(kBin.X_WB()));
  EXPECT_TRUE(in_bin.max_B.isApprox(Eigen::Vector3d(0.20, 0.15, 0.20)));
  const Eigen::Isometry3d X_WS(Eigen::Translation3d(0, 0, 1.5));
  const WorkingVolume below = DriftWorkingVolume(std::nullopt, X_WS);
  EXPECT_TRUE(below.X_WB.isApprox(X_WS));
  EXPECT_TRUE(below.max_B.isApprox(Eigen::Vector3d(0.5, 0.5, 1.0)));
}

}  // namespace
}  // namespace binpick
