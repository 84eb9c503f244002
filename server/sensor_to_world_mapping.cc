#include "server/sensor_to_world_mapping.h"

#include <optional>

#include "absl/strings/str_cat.h"
#include "server/pick_service.h"
#include "server/proto_convert.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;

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

SensorMount SensorMountOf(const v1::Calibration& c) {
  if (c.kind() != v1::CALIBRATION_KIND_HAND_EYE) return SensorMount::kFixed;
  switch (c.hand_eye().mode()) {
    case v1::HAND_EYE_MODE_EYE_IN_HAND: return SensorMount::kOnFlange;
    case v1::HAND_EYE_MODE_EYE_TO_HAND: return SensorMount::kFixed;
    default: return c.has_x_es() && !c.has_x_ws() ? SensorMount::kOnFlange : SensorMount::kFixed;
  }
}

absl::StatusOr<SensorToWorldMapping> SensorToWorldMappingFromCalibration(const v1::Calibration& c) {
  if (SensorMountOf(c) == SensorMount::kOnFlange) {
    return absl::FailedPreconditionError(absl::StrCat(
        c.name(), " is an eye-in-hand HAND_EYE calibration (sensor on the robot flange, X_ES): the sensor's pose in "
                  "world changes with every scan (X_WS = X_WE * X_ES), so it needs the flange pose X_WE of a scan"));
  }
  if (c.kind() == v1::CALIBRATION_KIND_PER_AREA) {
    absl::StatusOr<PerAreaCalibration> per_area = PerAreaFromProto(c);
    if (!per_area.ok()) return per_area.status();
    return SensorToWorldMapping(std::move(*per_area));
  }
  absl::StatusOr<Eigen::Isometry3d> X_WS = PoseFromProto(c.x_ws(), "calibration.X_WS");
  if (!X_WS.ok()) return X_WS.status();
  return SensorToWorldMapping(*X_WS);
}

absl::StatusOr<SensorToWorldMapping> SensorToWorldMappingForScan(const v1::Calibration& c, const v1::Pose* x_we) {
  const bool on_flange = SensorMountOf(c) == SensorMount::kOnFlange;
  if (!on_flange && x_we != nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "x_we (the flange pose at capture) was sent, but the cell's calibration ", c.name(), " (",
        v1::CalibrationKind_Name(c.kind()), ") is for a fixed sensor: either the camera is on the wrist and the cell "
        "needs an eye-in-hand calibration ('binpick calibrate hand-eye --mode eye-in-hand'), or the camera is fixed "
        "and the request must not carry x_we"));
  }
  if (!on_flange) return SensorToWorldMappingFromCalibration(c);
  if (x_we == nullptr) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the cell's calibration ", c.name(), " is eye-in-hand (sensor on the robot flange, X_ES): send x_we, the pose "
        "of the robot flange E in world at the moment of the capture (robot standing still), so the cloud can be put "
        "in world as X_WS = X_WE * X_ES"));
  }
  if (x_we->position_m_size() != 3 || x_we->quaternion_wxyz_size() != 4) {
    return absl::InvalidArgumentError(absl::StrCat("x_we needs position_m (3 values, metres) and quaternion_wxyz (4 "
                                                   "values), got ", x_we->position_m_size(), " and ",
                                                   x_we->quaternion_wxyz_size()));
  }
  absl::StatusOr<Eigen::Isometry3d> X_WE = PoseFromProto(*x_we, "x_we");
  if (!X_WE.ok()) return X_WE.status();
  absl::StatusOr<Eigen::Isometry3d> X_ES = PoseFromProto(c.x_es(), "calibration.X_ES");
  if (!X_ES.ok()) return X_ES.status();
  return SensorToWorldMapping(Eigen::Isometry3d(*X_WE * *X_ES));
}

absl::StatusOr<v1::Calibration> ActiveSensorToWorldCalibration(const ResourceRepository& repo,
                                                                const std::string& cell) {
  std::optional<v1::Calibration> newest;
  // Tie order: PER_AREA, SENSOR_TO_WORLD, HAND_EYE (an earlier kind keeps the place on an equal update_time).
  for (v1::CalibrationKind kind : {v1::CALIBRATION_KIND_PER_AREA, v1::CALIBRATION_KIND_SENSOR_TO_WORLD,
                                   v1::CALIBRATION_KIND_HAND_EYE}) {
    absl::StatusOr<v1::Calibration> active = ActiveCalibration(repo, cell, kind);
    if (!active.ok() && active.status().code() != absl::StatusCode::kFailedPrecondition) return active.status();
    if (!active.ok()) continue;
    if (!newest || !NewerOrSame(newest->update_time(), active->update_time())) newest = std::move(*active);
  }
  if (newest) return *std::move(newest);
  return absl::FailedPreconditionError(absl::StrCat(
      cell, " has no active SENSOR_TO_WORLD (or PER_AREA or HAND_EYE) calibration: run 'binpick calibrate points "
            "--cell ... --pairs pairs.csv', 'binpick calibrate pattern --cell ... --cloud pattern.ply --x-wp ...', "
            "'binpick calibrate areas --cell ... --pairs pairs.csv --grid 3x3' or 'binpick calibrate hand-eye --cell "
            "... --samples stations.csv --mode eye-in-hand|eye-to-hand'"));
}

}  // namespace binpick::server
