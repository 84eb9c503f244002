#include "engine/recognition3d/same_instance_pose.h"

#include <gtest/gtest.h>

#include "engine/recognition3d/pose_clustering.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

Eigen::Isometry3d Pose(const Eigen::Vector3d& p_SO, const Eigen::AngleAxisd& R_SO) {
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  X_SO.linear() = R_SO.toRotationMatrix();
  X_SO.translation() = p_SO;
  return X_SO;
}

TEST(SameInstancePose, HoldsWithinBothThresholdsAndFailsBeyondEither) {
  auto model = PartModel::Build(testing_parts::Elbow());
  ASSERT_TRUE(model.ok()) << model.status();
  ClusteringParams params;
  const SameInstancePose same(**model, params);
  const double max_t = params.max_translation_rel * (*model)->diameter_m();
  EXPECT_DOUBLE_EQ(same.max_translation_m(), max_t);
  const Eigen::Isometry3d X_SO =
      Pose(Eigen::Vector3d(0.02, -0.01, 0.9), Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  // Shifted along x: the anchor point moves by the shift.
  const auto shifted = [&](double dx) { return Eigen::Translation3d(dx, 0.0, 0.0) * X_SO; };
  EXPECT_TRUE(same(X_SO, shifted(0.9 * max_t)));
  EXPECT_FALSE(same(X_SO, shifted(1.1 * max_t)));
  // Turned about the anchor point.
  const Eigen::Vector3d anchor_S = X_SO * (*model)->symmetry().point_O;
  const auto turned = [&](double angle) {
    return Eigen::Translation3d(anchor_S) * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) *
           Eigen::Translation3d(-anchor_S) * X_SO;
  };
  EXPECT_TRUE(same(X_SO, turned(0.9 * params.max_rotation_rad)));
  EXPECT_FALSE(same(X_SO, turned(1.1 * params.max_rotation_rad)));
}

TEST(SameInstancePose, TakesTheSymmetryIntoAccount) {
  PartModelParams mp;
  mp.symmetry = testing_parts::ShaftSymmetry();
  auto shaft = PartModel::Build(testing_parts::Shaft(), mp);
  ASSERT_TRUE(shaft.ok()) << shaft.status();
  const SameInstancePose same(**shaft, ClusteringParams{});
  const Eigen::Isometry3d X_SO = Pose(Eigen::Vector3d(0.0, 0.0, 0.8), Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  // Half a turn about its own axis: the same instance of a rotationally symmetric shaft.
  const Eigen::Isometry3d spun = X_SO * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(same(X_SO, spun));
  // Its axis tipped by 45 degrees: another pose.
  const Eigen::Isometry3d tipped = X_SO * Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX());
  EXPECT_FALSE(same(X_SO, tipped));
}

}  // namespace
}  // namespace binpick
