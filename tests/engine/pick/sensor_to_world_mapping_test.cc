// SensorToWorldMapping (engine/pick/sensor_to_world_mapping.h): identity without a cell, exactly X_WS * X_SO for
// a rigid calibration, and per-area: origins through the per-area mapping, rotations from its local fit.
#include "engine/pick/sensor_to_world_mapping.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

Eigen::Isometry3d SomeX_WS() {
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = Eigen::AngleAxisd(3.0, Eigen::Vector3d(0.1, 1.0, 0.2).normalized()).toRotationMatrix();
  X_WS.translation() = Eigen::Vector3d(0.3, -0.1, 1.2);
  return X_WS;
}

Eigen::Isometry3d SomeX_SO() {
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  X_SO.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 0.3, -0.2).normalized()).toRotationMatrix();
  X_SO.translation() = Eigen::Vector3d(0.05, 0.02, 0.9);
  return X_SO;
}

TEST(SensorToWorldMapping, WithoutACalibrationEverythingStaysInTheSensorFrame) {
  const SensorToWorldMapping identity;
  EXPECT_TRUE(identity.MapPose(SomeX_SO()).isApprox(SomeX_SO(), 0.0));
  EXPECT_FALSE(identity.per_area());
}

TEST(SensorToWorldMapping, RigidMapsPosesAndCloudsExactlyByX_WS) {
  const SensorToWorldMapping rigid(SomeX_WS());
  const Eigen::Isometry3d expected = SomeX_WS() * SomeX_SO();
  EXPECT_TRUE(rigid.MapPose(SomeX_SO()).isApprox(expected, 0.0));
  PointCloud cloud_S;
  cloud_S.points = {Eigen::Vector3f(0.1f, 0.2f, 1.0f), Eigen::Vector3f::Constant(NAN)};
  const PointCloud cloud_W = rigid.MapCloud(cloud_S);
  EXPECT_TRUE(cloud_W.points[0].isApprox((SomeX_WS() * cloud_S.points[0].cast<double>()).cast<float>()));
  EXPECT_FALSE(cloud_W.points[1].allFinite());
}

// A 2x2 per-area calibration fitted to pairs with a 3 mm warp along world X across the grid.
TEST(SensorToWorldMapping, PerAreaPutsThePoseOriginWhereThePerAreaMappingPutsIt) {
  std::vector<Eigen::Vector3d> points_S, points_W;
  for (int i = 0; i <= 6; ++i) {
    for (int j = 0; j <= 4; ++j) {
      const Eigen::Vector3d p_W(0.1 * i, 0.1 * j, 0.02 * ((i + j) % 3));
      points_W.push_back(p_W + Eigen::Vector3d(0.003 * p_W.y() / 0.4, 0, 0));
      points_S.push_back(SomeX_WS().inverse() * p_W);
    }
  }
  PerAreaParams params;
  params.areas_x = params.areas_y = 2;
  absl::StatusOr<PerAreaCalibration> fit = FitPerAreaCalibration(points_S, points_W, params);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const SensorToWorldMapping per_area(*fit);
  ASSERT_TRUE(per_area.per_area());
  EXPECT_TRUE(per_area.X_WS().isApprox(fit->global.X_WS, 0.0));
  const Eigen::Isometry3d X_SO = Eigen::Translation3d(points_S[17]) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  const Eigen::Isometry3d X_WO = per_area.MapPose(X_SO);
  EXPECT_TRUE(X_WO.translation().isApprox(per_area.MapPoint(X_SO.translation()), 0.0));
  EXPECT_NEAR((X_WO.rotation().transpose() * X_WO.rotation() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_LT((X_WO.translation() - points_W[17]).norm(), 0.001);
}

}  // namespace
}  // namespace binpick
