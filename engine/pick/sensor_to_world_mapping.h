#pragma once
// SensorToWorldMapping: how a 3D pick maps its scene and results from the sensor frame S into the cell's world W:
// one rigid X_WS (a SENSOR_TO_WORLD calibration), or a per-area calibration (one rigid transform per area of a
// world X/Y grid, blended at the borders; engine/calibration/per_area_calibration.h), or the identity (no cell:
// everything stays in S).
//
// Per-area: cloud points are mapped one by one (MapCloud; normals are turned by the global rotation, the areas
// differ from it by a small fraction of a degree); poses X_SO are mapped by MapPose: the origin through the
// per-area mapping and the rotation from a local rigid fit of the mapping around the origin. Everything that only
// locates things (the bin ROI in S, clouds given in world, the sensor origin) uses the global transform X_WS().
// Immutable value type; thread-safe.

#include <optional>

#include <Eigen/Geometry>

#include "engine/calibration/per_area_calibration.h"
#include "engine/cloud/point_cloud.h"

namespace binpick {

class SensorToWorldMapping {
 public:
  SensorToWorldMapping() = default;  // identity: no cell, everything stays in S
  // A rigid calibration: p_W = X_WS * p_S.
  explicit SensorToWorldMapping(const Eigen::Isometry3d& X_WS) : X_WS_(X_WS) {}
  // A per-area calibration; X_WS() is its global transform.
  explicit SensorToWorldMapping(PerAreaCalibration per_area)
      : X_WS_(per_area.global.X_WS), per_area_(std::move(per_area)) {}

  // The rigid transform, or the global one of a per-area calibration (metres).
  const Eigen::Isometry3d& X_WS() const { return X_WS_; }
  bool per_area() const { return per_area_.has_value(); }

  // p_W of a sensor point p_S (metres).
  Eigen::Vector3d MapPoint(const Eigen::Vector3d& p_S) const;
  // X_WO of a pose X_SO (see the file comment); exactly X_WS * X_SO for a rigid mapping.
  Eigen::Isometry3d MapPose(const Eigen::Isometry3d& X_SO) const;
  // The cloud in W, same layout (NaN points stay NaN).
  PointCloud MapCloud(const PointCloud& cloud_S) const;

 private:
  Eigen::Isometry3d X_WS_ = Eigen::Isometry3d::Identity();
  std::optional<PerAreaCalibration> per_area_;
};

}  // namespace binpick
