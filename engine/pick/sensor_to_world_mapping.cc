#include "engine/pick/sensor_to_world_mapping.h"

#include <vector>

#include "engine/calibration/rigid_point_fit.h"

namespace binpick {
namespace {

// Half-size of the probe cross MapPose fits the local rotation on (metres): about a part's size.
constexpr double kPoseProbeM = 0.05;

}  // namespace

Eigen::Vector3d SensorToWorldMapping::MapPoint(const Eigen::Vector3d& p_S) const {
  return per_area_ ? MapSensorPointToWorld(*per_area_, p_S) : X_WS_ * p_S;
}

Eigen::Isometry3d SensorToWorldMapping::MapPose(const Eigen::Isometry3d& X_SO) const {
  if (!per_area_) return X_WS_ * X_SO;
  // Local rigid fit of the (smooth, piecewise blended) mapping on a cross of 7 points around the origin of O.
  std::vector<Eigen::Vector3d> probes_S = {X_SO.translation()}, probes_W;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      probes_S.push_back(X_SO * (sign * kPoseProbeM * Eigen::Vector3d::Unit(axis)));
    }
  }
  for (const Eigen::Vector3d& p_S : probes_S) probes_W.push_back(MapPoint(p_S));
  const Eigen::Isometry3d X_WS_local = KabschRigidFit(probes_S, probes_W);
  Eigen::Isometry3d X_WO = X_WS_local * X_SO;
  X_WO.translation() = probes_W.front();  // the origin exactly as the per-area mapping puts it
  return X_WO;
}

PointCloud SensorToWorldMapping::MapCloud(const PointCloud& cloud_S) const {
  if (!per_area_) return TransformCloud(cloud_S, X_WS_);
  PointCloud cloud_W = TransformCloud(cloud_S, X_WS_);  // normals turned by the global rotation, layout kept
  for (size_t i = 0; i < cloud_S.points.size(); ++i) {
    const Eigen::Vector3f& p = cloud_S.points[i];
    if (!p.allFinite()) continue;
    cloud_W.points[i] = MapSensorPointToWorld(*per_area_, p.cast<double>()).cast<float>();
  }
  return cloud_W;
}

}  // namespace binpick
