#include "engine/pick/planar_pose.h"

#include "engine/geometry/angles.h"

namespace binpick {

Eigen::Isometry3d PlanarPose(const PlanePose2d& pose_W, double plane_z_m, bool mirrored) {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = Eigen::Vector3d(pose_W.x_m, pose_W.y_m, plane_z_m);
  X_WO.linear() = Eigen::AngleAxisd(pose_W.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (mirrored) X_WO.linear() = X_WO.linear() * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return X_WO;
}

}  // namespace binpick
