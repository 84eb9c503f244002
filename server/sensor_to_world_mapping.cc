#include "server/sensor_to_world_mapping.h"

#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/calibration/rigid_point_fit.h"
#include "server/pick_service.h"
#include "server/proto_convert.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;

// Half-size of the probe cross MapPose fits the local rotation on (metres): about a part's size.
constexpr double kPoseProbeM = 0.05;

bool NewerOrSame(const google::protobuf::Timestamp& a, const google::protobuf::Timestamp& b) {
  return a.seconds() != b.seconds() ? a.seconds() > b.seconds() : a.nanos() >= b.nanos();
}

}  // namespace

absl::StatusOr<PerAreaCalibration> PerAreaFromProto(const v1::Calibration& c) {
  const std::string fix = absl::StrCat(c.name(), ": re-solve it with 'binpick calibrate areas'");
  if (c.areas_x() < 1 || c.areas_y() < 1 || c.areas_size() != c.areas_x() * c.areas_y() ||
      c.grid_min_m_size() != 2 || c.grid_max_m_size() != 2) {
    return absl::FailedPreconditionError(absl::StrCat(
        "PER_AREA calibration without a consistent grid (areas_x * areas_y areas, grid_min_m/grid_max_m): ", fix));
  }
  PerAreaCalibration out;
  out.params.areas_x = c.areas_x();
  out.params.areas_y = c.areas_y();
  out.params.x_min_m = c.grid_min_m(0);
  out.params.y_min_m = c.grid_min_m(1);
  out.params.x_max_m = c.grid_max_m(0);
  out.params.y_max_m = c.grid_max_m(1);
  out.params.blend_fraction = c.blend_fraction() > 0 ? c.blend_fraction() : 1.0;
  if (!(out.params.x_max_m > out.params.x_min_m) || !(out.params.y_max_m > out.params.y_min_m) ||
      !(out.params.blend_fraction <= 1.0)) {
    return absl::FailedPreconditionError(absl::StrCat("PER_AREA calibration with an empty grid: ", fix));
  }
  absl::StatusOr<Eigen::Isometry3d> X_WS = PoseFromProto(c.x_ws(), "calibration.X_WS");
  if (!X_WS.ok()) return X_WS.status();
  out.global.X_WS = *X_WS;
  for (int i = 0; i < c.areas_size(); ++i) {
    const std::string what = absl::StrCat("calibration.areas[", i, "].X_WS");
    absl::StatusOr<Eigen::Isometry3d> X = PoseFromProto(c.areas(i).x_ws(), what.c_str());
    if (!X.ok()) return X.status();
    out.X_WS_area.push_back(*X);
    out.own_points.push_back(c.areas(i).own_point_count());
    out.used_points.push_back(c.areas(i).used_point_count());
    out.area_rms_m.push_back(c.areas(i).rms_mm() * 1e-3);
  }
  return out;
}

absl::StatusOr<SensorToWorldMapping> SensorToWorldMapping::FromCalibration(const v1::Calibration& c) {
  SensorToWorldMapping out;
  if (c.kind() == v1::CALIBRATION_KIND_PER_AREA) {
    absl::StatusOr<PerAreaCalibration> per_area = PerAreaFromProto(c);
    if (!per_area.ok()) return per_area.status();
    out.X_WS_ = per_area->global.X_WS;
    out.per_area_ = std::move(*per_area);
    return out;
  }
  absl::StatusOr<Eigen::Isometry3d> X = PoseFromProto(c.x_ws(), "calibration.X_WS");
  if (!X.ok()) return X.status();
  out.X_WS_ = *X;
  return out;
}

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

absl::StatusOr<v1::Calibration> ActiveSensorToWorldCalibration(const ResourceRepository& repo,
                                                                const std::string& cell) {
  absl::StatusOr<v1::Calibration> rigid = ActiveCalibration(repo, cell, v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
  absl::StatusOr<v1::Calibration> per_area = ActiveCalibration(repo, cell, v1::CALIBRATION_KIND_PER_AREA);
  if (!rigid.ok() && rigid.status().code() != absl::StatusCode::kFailedPrecondition) return rigid.status();
  if (!per_area.ok() && per_area.status().code() != absl::StatusCode::kFailedPrecondition) return per_area.status();
  if (per_area.ok() && (!rigid.ok() || NewerOrSame(per_area->update_time(), rigid->update_time()))) return per_area;
  if (rigid.ok()) return rigid;
  return absl::FailedPreconditionError(absl::StrCat(
      cell, " has no active SENSOR_TO_WORLD (or PER_AREA) calibration: run 'binpick calibrate points --cell ... "
            "--pairs pairs.csv', 'binpick calibrate pattern --cell ... --cloud pattern.ply --x-wp ...' or "
            "'binpick calibrate areas --cell ... --pairs pairs.csv --grid 3x3'"));
}

}  // namespace binpick::server
