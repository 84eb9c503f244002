#include "server/sensor_to_world_mapping.h"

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

absl::StatusOr<SensorToWorldMapping> SensorToWorldMappingFromCalibration(const v1::Calibration& c) {
  if (c.kind() == v1::CALIBRATION_KIND_PER_AREA) {
    absl::StatusOr<PerAreaCalibration> per_area = PerAreaFromProto(c);
    if (!per_area.ok()) return per_area.status();
    return SensorToWorldMapping(std::move(*per_area));
  }
  absl::StatusOr<Eigen::Isometry3d> X_WS = PoseFromProto(c.x_ws(), "calibration.X_WS");
  if (!X_WS.ok()) return X_WS.status();
  return SensorToWorldMapping(*X_WS);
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
