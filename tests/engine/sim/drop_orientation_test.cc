#include "engine/sim/drop_orientation.h"

#include <cmath>

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(DropOrientation, UniformRandomRotationsAreRotationsWithNoPreferredAxis) {
  std::mt19937 rng(3);
  Eigen::Vector3d mean_z = Eigen::Vector3d::Zero();
  constexpr int kDraws = 4000;
  for (int i = 0; i < kDraws; ++i) {
    const Eigen::Matrix3d R = UniformRandomRotation(rng);
    ASSERT_TRUE((R.transpose() * R).isIdentity(1e-12));
    ASSERT_NEAR(R.determinant(), 1.0, 1e-12);
    mean_z += R.col(2);
  }
  EXPECT_LT((mean_z / kDraws).norm(), 0.05);  // a random unit vector averages to ~0 (sigma ~ 0.01 per axis)
}

TEST(DropOrientation, SettledPlateLiesOnItsLargestFaceMostOftenAndExactlyFlatWithoutTilt) {
  // A 100 x 50 x 10 mm plate: faces normal to z hold 0.005 / (0.0005 + 0.001 + 0.005) = 77 % of the area.
  const TriangleMesh plate_O = MakeBoxMesh(Eigen::Vector3d(0.10, 0.05, 0.01));
  std::mt19937 rng(5);
  int flat = 0;
  constexpr int kDraws = 2000;
  for (int i = 0; i < kDraws; ++i) {
    const Eigen::Matrix3d R_BO = SettledRotation(plate_O, 0.0, rng);
    int vertical_axes = 0;
    for (int axis = 0; axis < 3; ++axis) vertical_axes += std::abs(R_BO.col(axis).z()) > 1.0 - 1e-9;
    ASSERT_EQ(vertical_axes, 1) << "without tilt a box axis of O points straight down";
    flat += std::abs(R_BO.col(2).z()) > 1.0 - 1e-9;
  }
  EXPECT_NEAR(static_cast<double>(flat) / kDraws, 0.005 / 0.0065, 0.03);
}

TEST(DropOrientation, SettledTiltStaysWithinItsMaximum) {
  const TriangleMesh plate_O = MakeBoxMesh(Eigen::Vector3d(0.10, 0.05, 0.01));
  std::mt19937 rng(6);
  const double tilt_max_rad = 0.2;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Matrix3d R_BO = SettledRotation(plate_O, tilt_max_rad, rng);
    double largest_cos = 0.0;  // of the angle between the vertical and the box axis closest to it
    for (int axis = 0; axis < 3; ++axis) largest_cos = std::max(largest_cos, std::abs(R_BO.col(axis).z()));
    ASSERT_GE(largest_cos, std::cos(tilt_max_rad) - 1e-12);
  }
}

}  // namespace
}  // namespace binpick
