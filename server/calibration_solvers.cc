// CalibrationService.SolvePerArea and SolveHandEye: thin adapters from the request to
// engine/calibration/per_area_calibration.h and hand_eye_calibration.h, storing the result as a calibration of
// the cell. Nothing is stored when the input is refused or the solver fails.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/calibration/hand_eye_calibration.h"
#include "engine/calibration/per_area_calibration.h"
#include "engine/calibration/rigid_point_fit.h"
#include "engine/geometry/angles.h"
#include "engine/pick/cell_regions.h"
#include "server/auth.h"
#include "server/pick_convert.h"
#include "server/proto_convert.h"
#include "server/resource_services.h"
#include "server/resource_validation.h"

namespace binpick::server {
namespace {

std::string NoteWith(const std::string& note, const std::string& method) {
  return note.empty() ? absl::StrCat("solved with ", method) : absl::StrCat(note, " (solved with ", method, ")");
}

// The gridded world X/Y rectangle (metres): the request's, else the cell bin's bounding rectangle, else the
// world points' bounding rectangle.
absl::Status GridRegion(const v1::SolvePerAreaRequest& req, const v1::Cell& cell,
                        const std::vector<Eigen::Vector3d>& points_W, PerAreaParams* params) {
  if (req.grid_min_mm_size() != 0 || req.grid_max_mm_size() != 0) {
    if (req.grid_min_mm_size() != 2 || req.grid_max_mm_size() != 2) {
      return absl::InvalidArgumentError("grid_min_mm and grid_max_mm need 2 values each (world x, y in mm)");
    }
    params->x_min_m = 1e-3 * req.grid_min_mm(0);
    params->y_min_m = 1e-3 * req.grid_min_mm(1);
    params->x_max_m = 1e-3 * req.grid_max_mm(0);
    params->y_max_m = 1e-3 * req.grid_max_mm(1);
  } else {
    absl::StatusOr<std::optional<CellBin>> bin = CellBinFromProto(cell);
    if (!bin.ok()) return bin.status();
    const Eigen::AlignedBox2d box = PerAreaGridRectangle_W(*bin, points_W);
    params->x_min_m = box.min().x();
    params->y_min_m = box.min().y();
    params->x_max_m = box.max().x();
    params->y_max_m = box.max().y();
  }
  if (!std::isfinite(params->x_min_m) || !std::isfinite(params->y_min_m) || !std::isfinite(params->x_max_m) ||
      !std::isfinite(params->y_max_m) || !(params->x_max_m > params->x_min_m) ||
      !(params->y_max_m > params->y_min_m)) {
    return absl::InvalidArgumentError(
        "the per-area grid rectangle is empty or not finite: give grid_min_mm < grid_max_mm (world x, y), or "
        "points that span world X and Y");
  }
  return absl::OkStatus();
}

// The stored form of a solved per-area calibration: grid, global and per-area transforms, residuals of the blended
// mapping per pair; both RMS figures over the global fit's inliers (the pairs RANSAC kept), so they compare the
// same points.
v1::Calibration PerAreaCalibrationProto(const PerAreaCalibration& fit, const PerAreaParams& params,
                                        const std::vector<Eigen::Vector3d>& points_S,
                                        const std::vector<Eigen::Vector3d>& points_W) {
  v1::Calibration calibration;
  calibration.set_kind(v1::CALIBRATION_KIND_PER_AREA);
  *calibration.mutable_x_ws() = PoseToProto(fit.global.X_WS);
  calibration.set_areas_x(params.areas_x);
  calibration.set_areas_y(params.areas_y);
  calibration.add_grid_min_m(params.x_min_m);
  calibration.add_grid_min_m(params.y_min_m);
  calibration.add_grid_max_m(params.x_max_m);
  calibration.add_grid_max_m(params.y_max_m);
  calibration.set_blend_fraction(params.blend_fraction);
  const double dx = (params.x_max_m - params.x_min_m) / params.areas_x;
  const double dy = (params.y_max_m - params.y_min_m) / params.areas_y;
  for (int iy = 0; iy < params.areas_y; ++iy) {
    for (int ix = 0; ix < params.areas_x; ++ix) {
      const int a = iy * params.areas_x + ix;
      v1::AreaTransform* area = calibration.add_areas();
      area->add_min_m(params.x_min_m + ix * dx);
      area->add_min_m(params.y_min_m + iy * dy);
      area->add_max_m(params.x_min_m + (ix + 1) * dx);
      area->add_max_m(params.y_min_m + (iy + 1) * dy);
      *area->mutable_x_ws() = PoseToProto(fit.X_WS_area[a]);
      area->set_own_point_count(fit.own_points[a]);
      area->set_used_point_count(fit.used_points[a]);
      area->set_rms_mm(fit.area_rms_m[a] * 1e3);
    }
  }
  double sum2 = 0.0;
  int n = 0;
  for (size_t i = 0; i < points_S.size(); ++i) {
    const double r = (MapSensorPointToWorld(fit, points_S[i]) - points_W[i]).norm();
    calibration.add_residuals_mm(r * 1e3);
    if (fit.global.inliers[i]) {
      sum2 += r * r;
      ++n;
    }
  }
  calibration.set_rms_mm(n > 0 ? 1e3 * std::sqrt(sum2 / n) : 0.0);
  calibration.set_single_transform_rms_mm(fit.global.rms_m * 1e3);
  calibration.set_inlier_count(fit.global.num_inliers);
  return calibration;
}

absl::StatusOr<Eigen::Isometry3d> SamplePose(const v1::HandEyeSample& s, bool flange, int i) {
  const v1::Pose& pose = flange ? s.x_we() : s.x_sp();
  const std::string what = absl::StrCat("samples[", i, "].", flange ? "X_WE" : "X_SP");
  if (pose.position_m_size() != 3 || pose.quaternion_wxyz_size() != 4) {
    return absl::InvalidArgumentError(absl::StrCat(what, " must be set (3 position_m and 4 quaternion_wxyz values)"));
  }
  return PoseFromProto(pose, what.c_str());
}

}  // namespace

Status CalibrationServiceImpl::SolvePerArea(ServerContext* c, const v1::SolvePerAreaRequest* req,
                                            v1::Calibration* resp) {
  return rpc_->Run(c, "SolvePerArea", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->parent(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->parent()); !s.ok()) return s;
    if (absl::Status s = ValidateId(req->calibration_id(), "calibration_id"); !s.ok()) return s;
    absl::StatusOr<v1::Cell> cell = repo_->Get<v1::Cell>(req->parent(), 0, false);
    if (!cell.ok()) return cell.status();

    PerAreaParams params;
    params.areas_x = req->areas_x() == 0 ? 3 : req->areas_x();
    params.areas_y = req->areas_y() == 0 ? 3 : req->areas_y();
    if (params.areas_x < 1 || params.areas_x > 20 || params.areas_y < 1 || params.areas_y > 20) {
      return absl::InvalidArgumentError("areas_x and areas_y must be 1..20 (0 = 3), e.g. --grid 3x3");
    }
    params.min_points_per_area = req->min_points_per_area() == 0 ? 6 : req->min_points_per_area();
    if (params.min_points_per_area < 3) return absl::InvalidArgumentError("min_points_per_area must be >= 3 (0 = 6)");
    if (!std::isfinite(req->inlier_threshold_mm()) || req->inlier_threshold_mm() < 0) {
      return absl::InvalidArgumentError("inlier_threshold_mm must be >= 0 (0 = 10 mm)");
    }
    if (req->inlier_threshold_mm() > 0) params.point_fit.ransac_threshold_m = 1e-3 * req->inlier_threshold_mm();

    std::vector<Eigen::Vector3d> points_S, points_W;
    for (const v1::SensorWorldPair& p : req->pairs()) {
      points_S.emplace_back(1e-3 * Eigen::Vector3d(p.sensor_x_mm(), p.sensor_y_mm(), p.sensor_z_mm()));
      points_W.emplace_back(1e-3 * Eigen::Vector3d(p.world_x_mm(), p.world_y_mm(), p.world_z_mm()));
    }
    // Pairs first (count, NaN, collinear), so that the grid rectangle is computed from sane points.
    if (absl::Status s = ValidatePointPairs(points_S, points_W, params.point_fit); !s.ok()) return s;
    if (absl::Status s = GridRegion(*req, *cell, points_W, &params); !s.ok()) return s;
    absl::StatusOr<PerAreaCalibration> fit = FitPerAreaCalibration(points_S, points_W, params);
    if (!fit.ok()) return fit.status();

    v1::Calibration calibration = PerAreaCalibrationProto(*fit, params, points_S, points_W);
    calibration.set_active(!req->leave_inactive());
    calibration.set_note(NoteWith(
        req->note(), absl::StrCat("per-area ", params.areas_x, "x", params.areas_y, " grid over ",
                                  points_S.size(), " points: rms ", calibration.rms_mm(), " mm vs ",
                                  calibration.single_transform_rms_mm(), " mm for one transform")));
    const std::string name = absl::StrCat(req->parent(), "/calibrations/", req->calibration_id());
    absl::StatusOr<v1::Calibration> stored = repo_->Create(calibration, name, req->parent());
    if (!stored.ok()) return stored.status();
    *resp = std::move(*stored);
    return absl::OkStatus();
  });
}

Status CalibrationServiceImpl::SolveHandEye(ServerContext* c, const v1::SolveHandEyeRequest* req,
                                            v1::Calibration* resp) {
  return rpc_->Run(c, "SolveHandEye", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->parent(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->parent()); !s.ok()) return s;
    if (absl::Status s = ValidateId(req->calibration_id(), "calibration_id"); !s.ok()) return s;
    if (absl::StatusOr<v1::Cell> cell = repo_->Get<v1::Cell>(req->parent(), 0, false); !cell.ok()) {
      return cell.status();
    }
    const v1::HandEyeMode mode = req->mode();
    if (mode != v1::HAND_EYE_MODE_EYE_IN_HAND && mode != v1::HAND_EYE_MODE_EYE_TO_HAND) {
      return absl::InvalidArgumentError(
          "mode must be HAND_EYE_MODE_EYE_IN_HAND (sensor on the flange) or HAND_EYE_MODE_EYE_TO_HAND (fixed "
          "sensor, pattern on the flange)");
    }
    if (req->shuffle_trials() < 0 || req->shuffle_trials() > 50) {
      return absl::InvalidArgumentError("shuffle_trials must be 0..50 (0 = 5)");
    }
    if (req->samples_size() < 3) {
      return absl::InvalidArgumentError(absl::StrCat(
          "hand-eye needs >= 3 stations (better 10-20, rotated about different axes), got ", req->samples_size()));
    }
    std::vector<HandEyeSample> samples;
    for (int i = 0; i < req->samples_size(); ++i) {
      absl::StatusOr<Eigen::Isometry3d> X_WE = SamplePose(req->samples(i), true, i);
      if (!X_WE.ok()) return X_WE.status();
      absl::StatusOr<Eigen::Isometry3d> X_SP = SamplePose(req->samples(i), false, i);
      if (!X_SP.ok()) return X_SP.status();
      samples.push_back({*X_WE, *X_SP});
    }
    HandEyeParams params;
    params.shuffle_trials = req->shuffle_trials() == 0 ? 5 : req->shuffle_trials();

    v1::Calibration calibration;
    calibration.set_kind(v1::CALIBRATION_KIND_HAND_EYE);
    calibration.set_active(!req->leave_inactive());
    v1::HandEyeResult* result = calibration.mutable_hand_eye();
    result->set_mode(mode);
    HandEyeQuality quality;
    if (mode == v1::HAND_EYE_MODE_EYE_IN_HAND) {
      absl::StatusOr<EyeInHandCalibration> solved = CalibrateEyeInHand(samples, params);
      if (!solved.ok()) return solved.status();
      *calibration.mutable_x_es() = PoseToProto(solved->X_ES);
      *result->mutable_x_wp() = PoseToProto(solved->X_WP);
      quality = solved->quality;
    } else {
      absl::StatusOr<EyeToHandCalibration> solved = CalibrateEyeToHand(samples, params);
      if (!solved.ok()) return solved.status();
      *calibration.mutable_x_ws() = PoseToProto(solved->X_WS);
      *result->mutable_x_ep() = PoseToProto(solved->X_EP);
      quality = solved->quality;
    }
    result->set_method(quality.method);
    for (double r : quality.residual_translation_m) calibration.add_residuals_mm(r * 1e3);
    for (double r : quality.residual_rotation_rad) result->add_residuals_deg(r * kRadToDeg);
    calibration.set_rms_mm(quality.rms_translation_m * 1e3);
    result->set_rms_deg(quality.rms_rotation_rad * kRadToDeg);
    result->set_shuffle_spread_mm(quality.shuffle_spread_translation_m * 1e3);
    result->set_shuffle_spread_deg(quality.shuffle_spread_rotation_rad * kRadToDeg);
    result->set_shuffle_trials(params.shuffle_trials);
    calibration.set_inlier_count(static_cast<int>(samples.size()));
    calibration.set_note(NoteWith(
        req->note(), absl::StrCat("hand-eye ", mode == v1::HAND_EYE_MODE_EYE_IN_HAND ? "eye-in-hand" : "eye-to-hand",
                                  " (", quality.method, ") over ", samples.size(), " stations")));
    const std::string name = absl::StrCat(req->parent(), "/calibrations/", req->calibration_id());
    absl::StatusOr<v1::Calibration> stored = repo_->Create(calibration, name, req->parent());
    if (!stored.ok()) return stored.status();
    *resp = std::move(*stored);
    return absl::OkStatus();
  });
}

}  // namespace binpick::server
