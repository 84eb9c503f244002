#pragma once
// The sensor -> world mapping of a cell's clouds (PlanPicks, the drift check): the rigid X_WS of the active
// SENSOR_TO_WORLD calibration, or the active PER_AREA calibration (one rigid transform per area of a world X/Y
// grid, blended at the borders; engine/calibration/per_area_calibration.h) when that one is newer.
//
// Per-area in PlanPicks: cloud points are mapped one by one (MapCloud; normals are turned by the global rotation,
// the areas differ from it by a small fraction of a degree); detection poses X_SO are mapped by MapPose: the
// origin through the per-area mapping and the rotation from a local rigid fit of the mapping around the origin.
// Everything that only locates things (the bin ROI in S, clouds given in world, the sensor origin) uses the
// global transform X_WS().

#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "engine/calibration/per_area_calibration.h"
#include "engine/cloud/point_cloud.h"
#include "server/resource_repository.h"

namespace binpick::server {

class SensorToWorldMapping {
 public:
  SensorToWorldMapping() = default;  // identity: no cell, everything stays in S

  // From a PER_AREA calibration, or any other calibration as the rigid transform of its x_ws. FailedPrecondition for a PER_AREA
  // calibration without a consistent grid (made by hand: re-solve it with `binpick calibrate areas`),
  // InvalidArgument for a bad pose.
  static absl::StatusOr<SensorToWorldMapping> FromCalibration(const binpick::v1::Calibration& calibration);

  // The rigid transform, or the global one of a per-area calibration (metres).
  const Eigen::Isometry3d& X_WS() const { return X_WS_; }
  bool per_area() const { return per_area_.has_value(); }

  Eigen::Vector3d MapPoint(const Eigen::Vector3d& p_S) const;
  // X_WO of a pose X_SO (see the file comment); exact X_WS * X_SO for a rigid mapping.
  Eigen::Isometry3d MapPose(const Eigen::Isometry3d& X_SO) const;
  PointCloud MapCloud(const PointCloud& cloud_S) const;

 private:
  Eigen::Isometry3d X_WS_ = Eigen::Isometry3d::Identity();
  std::optional<PerAreaCalibration> per_area_;
};

// The engine's per-area calibration stored in a PER_AREA Calibration (grid, global x_ws, areas).
absl::StatusOr<PerAreaCalibration> PerAreaFromProto(const binpick::v1::Calibration& calibration);

// The calibration PlanPicks maps a cell's clouds with: the newer (update_time) of the active SENSOR_TO_WORLD and
// the active PER_AREA calibration (PER_AREA on a tie). FailedPrecondition naming SENSOR_TO_WORLD and the
// commands that make one when the cell has neither.
absl::StatusOr<binpick::v1::Calibration> ActiveSensorToWorldCalibration(const ResourceRepository& repo,
                                                                        const std::string& cell);

}  // namespace binpick::server
