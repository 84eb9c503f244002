#include "server/resource_services.h"

#include <cmath>
#include <optional>

#include "absl/strings/str_cat.h"
#include "engine/calibration/calibration_drift.h"
#include "engine/calibration/homography.h"
#include "engine/calibration/pattern_calibration.h"
#include "engine/calibration/rigid_point_fit.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/recognition2d/gray_image_decode.h"
#include "engine/pick/cell_regions.h"
#include "server/pick_convert.h"
#include "server/pick_service.h"
#include "server/proto_convert.h"
#include "server/resource_validation.h"
#include "server/sensor_to_world_mapping.h"

namespace binpick::server {
namespace {

// Assigns a StatusOr's value to *out or returns its status.
template <typename T, typename Out>
absl::Status Assign(absl::StatusOr<T> result, Out* out) {
  if (!result.ok()) return result.status();
  *out = std::move(*result);
  return absl::OkStatus();
}

template <typename Msg, typename Repeated>
absl::Status AssignPage(absl::StatusOr<Page<Msg>> page, Repeated* items, std::string* next) {
  if (!page.ok()) return page.status();
  for (Msg& m : page->items) *items->Add() = std::move(m);
  *next = page->next_page_token;
  return absl::OkStatus();
}

bool Full(v1::View view, bool is_get) { return view == v1::VIEW_FULL || (is_get && view == v1::VIEW_UNSPECIFIED); }

// X_WS (with residuals) from a solve request: point pairs (RANSAC) or the pattern pose pair.
struct SensorToWorldSolution {
  Eigen::Isometry3d X_WS;
  std::vector<double> residuals_m;
  int inliers = 0;
  double rms_m = 0.0;
  std::string method;
  std::optional<Eigen::Isometry3d> X_SP;  // pattern forms: the pattern pose in S used
};

// X_SP of the default sphere pattern measured in the request's pattern cloud (sensor frame).
absl::StatusOr<PatternMeasurement> MeasurePatternCloud(const v1::PointCloud& c) {
  if (c.in_world()) {
    return absl::InvalidArgumentError("pattern_cloud must be in the sensor frame S (in_world unset)");
  }
  const double metres_per_unit = MetresPerUnit(c.unit());
  if (metres_per_unit == 0.0) {
    return absl::InvalidArgumentError("pattern_cloud.unit must be set (LENGTH_UNIT_METRE, LENGTH_UNIT_MILLIMETRE, ...)");
  }
  absl::StatusOr<PointCloud> cloud = UnpackXyzCloud(c.points_xyz_f32(), "", metres_per_unit, c.width_px(), c.height_px());
  if (!cloud.ok()) return absl::Status(cloud.status().code(), absl::StrCat("pattern_cloud: ", cloud.status().message()));
  std::vector<Eigen::Vector3d> cloud_S;
  cloud_S.reserve(cloud->points.size());
  for (const Eigen::Vector3f& p : cloud->points) {
    if (p.allFinite()) cloud_S.push_back(p.cast<double>());
  }
  absl::StatusOr<PatternMeasurement> measured = MeasureSpherePatternInCloud(cloud_S, DefaultSpherePattern());
  if (!measured.ok()) {
    return absl::Status(measured.status().code(),
                        absl::StrCat("pattern_cloud: ", measured.status().message(),
                                     ". The cloud must show the sphere pattern of the README (6 spheres of 40 mm on "
                                     "a plate), at least 3 spheres fully in view, cropped to the bin, unit right"));
  }
  return measured;
}

absl::StatusOr<SensorToWorldSolution> SolveSensorToWorldRequestX(const v1::SolveSensorToWorldRequest& req) {
  SensorToWorldSolution out;
  if ((req.pairs_size() > 0) + req.has_x_sp() + req.has_pattern_cloud() > 1) {
    return absl::InvalidArgumentError("give one measurement: pairs, or X_WP with X_SP, or X_WP with pattern_cloud");
  }
  if (req.pairs_size() > 0) {
    std::vector<Eigen::Vector3d> points_S, points_W;
    for (const v1::SensorWorldPair& p : req.pairs()) {
      points_S.emplace_back(1e-3 * Eigen::Vector3d(p.sensor_x_mm(), p.sensor_y_mm(), p.sensor_z_mm()));
      points_W.emplace_back(1e-3 * Eigen::Vector3d(p.world_x_mm(), p.world_y_mm(), p.world_z_mm()));
    }
    RigidPointFitParams params;
    if (req.inlier_threshold_mm() > 0) params.ransac_threshold_m = 1e-3 * req.inlier_threshold_mm();
    absl::StatusOr<RigidPointFit> fit = FitRigidTransform(points_S, points_W, params);
    if (!fit.ok()) return fit.status();
    out.X_WS = fit->X_WS;
    out.residuals_m = fit->residuals_m;
    out.inliers = fit->num_inliers;
    out.rms_m = fit->rms_m;
    out.method = "point pairs (Kabsch/Umeyama without scale, RANSAC)";
    return out;
  }
  if (!req.has_x_wp() || (!req.has_x_sp() && !req.has_pattern_cloud())) {
    return absl::InvalidArgumentError(
        "give >= 3 pairs, or X_WP (pattern taught in world) with X_SP (measured) or with pattern_cloud (a cloud of "
        "the pattern to measure X_SP in)");
  }
  absl::StatusOr<Eigen::Isometry3d> X_WP = server::PoseFromProto(req.x_wp(), "X_WP");
  if (!X_WP.ok()) return X_WP.status();
  Eigen::Isometry3d X_SP;
  if (req.has_pattern_cloud()) {
    absl::StatusOr<PatternMeasurement> measured = MeasurePatternCloud(req.pattern_cloud());
    if (!measured.ok()) return measured.status();
    X_SP = measured->X_SP;
    out.residuals_m = measured->residuals_m;  // per pattern sphere; -1 when unseen
    out.inliers = measured->num_matched;
    out.rms_m = measured->rms_m;
    out.method = absl::StrCat("sphere pattern measured in the cloud (", measured->num_matched,
                              " of 6 spheres), X_WS = X_WP * X_SP^-1");
  } else {
    absl::StatusOr<Eigen::Isometry3d> given = server::PoseFromProto(req.x_sp(), "X_SP");
    if (!given.ok()) return given.status();
    X_SP = *given;
    out.method = "pattern user frame (X_WS = X_WP * X_SP^-1)";
  }
  absl::StatusOr<Eigen::Isometry3d> X_WS = SensorToWorldFromPattern(*X_WP, X_SP);
  if (!X_WS.ok()) return X_WS.status();
  out.X_WS = *X_WS;
  out.X_SP = X_SP;
  return out;
}

absl::StatusOr<std::string> NewName(const std::string& collection, const std::string& id, const char* what) {
  if (absl::Status s = ValidateId(id, what); !s.ok()) return s;
  return absl::StrCat(collection, "/", id);
}

}  // namespace

// ---- parts: everyone authenticated reads, admin writes ----

Status PartServiceImpl::GetPart(ServerContext* c, const v1::GetPartRequest* req, v1::Part* resp) {
  return rpc_->Run(c, "GetPart", [&](const Principal&) {
    return Assign(repo_->Get<v1::Part>(req->name(), req->revision(), Full(req->view(), true)), resp);
  });
}
Status PartServiceImpl::ListParts(ServerContext* c, const v1::ListPartsRequest* req, v1::ListPartsResponse* resp) {
  return rpc_->Run(c, "ListParts", [&](const Principal&) {
    return AssignPage(repo_->List<v1::Part>("", req->page_size(), req->page_token(), Full(req->view(), false)),
                      resp->mutable_parts(), resp->mutable_next_page_token());
  });
}
Status PartServiceImpl::CreatePart(ServerContext* c, const v1::CreatePartRequest* req, v1::Part* resp) {
  return rpc_->Run(c, "CreatePart", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "create parts"); !s.ok()) return s;
    absl::StatusOr<std::string> name = NewName("parts", req->part_id(), "part_id");
    if (!name.ok()) return name.status();
    return Assign(repo_->Create(req->part(), *name, "", "", rpc_->StopFor(*c)), resp);
  });
}
Status PartServiceImpl::UpdatePart(ServerContext* c, const v1::UpdatePartRequest* req, v1::Part* resp) {
  return rpc_->Run(c, "UpdatePart", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "change parts"); !s.ok()) return s;
    return Assign(repo_->Update(req->part(), req->update_mask(), rpc_->StopFor(*c)), resp);
  });
}
Status PartServiceImpl::DeletePart(ServerContext* c, const v1::DeletePartRequest* req, Empty*) {
  return rpc_->Run(c, "DeletePart", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "delete parts"); !s.ok()) return s;
    if (absl::StatusOr<std::string> id = IdOf(req->name(), "parts"); !id.ok()) return id.status();
    return repo_->Delete(req->name());
  });
}

// ---- grippers: everyone authenticated reads, admin writes ----

Status GripperServiceImpl::GetGripper(ServerContext* c, const v1::GetGripperRequest* req, v1::Gripper* resp) {
  return rpc_->Run(c, "GetGripper", [&](const Principal&) {
    return Assign(repo_->Get<v1::Gripper>(req->name(), req->revision(), Full(req->view(), true)), resp);
  });
}
Status GripperServiceImpl::ListGrippers(ServerContext* c, const v1::ListGrippersRequest* req,
                                        v1::ListGrippersResponse* resp) {
  return rpc_->Run(c, "ListGrippers", [&](const Principal&) {
    return AssignPage(repo_->List<v1::Gripper>("", req->page_size(), req->page_token(), Full(req->view(), false)),
                      resp->mutable_grippers(), resp->mutable_next_page_token());
  });
}
Status GripperServiceImpl::CreateGripper(ServerContext* c, const v1::CreateGripperRequest* req, v1::Gripper* resp) {
  return rpc_->Run(c, "CreateGripper", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "create grippers"); !s.ok()) return s;
    absl::StatusOr<std::string> name = NewName("grippers", req->gripper_id(), "gripper_id");
    if (!name.ok()) return name.status();
    return Assign(repo_->Create(req->gripper(), *name, "", "", rpc_->StopFor(*c)), resp);
  });
}
Status GripperServiceImpl::UpdateGripper(ServerContext* c, const v1::UpdateGripperRequest* req, v1::Gripper* resp) {
  return rpc_->Run(c, "UpdateGripper", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "change grippers"); !s.ok()) return s;
    return Assign(repo_->Update(req->gripper(), req->update_mask(), rpc_->StopFor(*c)), resp);
  });
}
Status GripperServiceImpl::DeleteGripper(ServerContext* c, const v1::DeleteGripperRequest* req, Empty*) {
  return rpc_->Run(c, "DeleteGripper", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "delete grippers"); !s.ok()) return s;
    if (absl::StatusOr<std::string> id = IdOf(req->name(), "grippers"); !id.ok()) return id.status();
    return repo_->Delete(req->name());
  });
}

// ---- cells: admin creates/deletes; a cell token reads and updates its own cell ----

Status CellServiceImpl::GetCell(ServerContext* c, const v1::GetCellRequest* req, v1::Cell* resp) {
  return rpc_->Run(c, "GetCell", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->name(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->name()); !s.ok()) return s;
    return Assign(repo_->Get<v1::Cell>(req->name(), req->revision(), true), resp);
  });
}
Status CellServiceImpl::ListCells(ServerContext* c, const v1::ListCellsRequest* req, v1::ListCellsResponse* resp) {
  return rpc_->Run(c, "ListCells", [&](const Principal& who) -> absl::Status {
    if (who.kind == Principal::Kind::kCell) {  // a cell sees itself only
      return Assign(repo_->Get<v1::Cell>(who.cell, 0, true), resp->add_cells());
    }
    return AssignPage(repo_->List<v1::Cell>("", req->page_size(), req->page_token(), true), resp->mutable_cells(),
                      resp->mutable_next_page_token());
  });
}
Status CellServiceImpl::CreateCell(ServerContext* c, const v1::CreateCellRequest* req, v1::Cell* resp) {
  return rpc_->Run(c, "CreateCell", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "create cells"); !s.ok()) return s;
    absl::StatusOr<std::string> name = NewName("cells", req->cell_id(), "cell_id");
    if (!name.ok()) return name.status();
    const std::string token = NewCellToken();
    if (absl::Status s = Assign(repo_->Create(req->cell(), *name, "", Sha256Hex(token)), resp); !s.ok()) return s;
    resp->set_token(token);
    return absl::OkStatus();
  });
}
Status CellServiceImpl::UpdateCell(ServerContext* c, const v1::UpdateCellRequest* req, v1::Cell* resp) {
  return rpc_->Run(c, "UpdateCell", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->cell().name(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->cell().name()); !s.ok()) return s;
    return Assign(repo_->Update(req->cell(), req->update_mask()), resp);
  });
}
Status CellServiceImpl::DeleteCell(ServerContext* c, const v1::DeleteCellRequest* req, Empty*) {
  return rpc_->Run(c, "DeleteCell", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "delete cells"); !s.ok()) return s;
    if (absl::StatusOr<std::string> id = IdOf(req->name(), "cells"); !id.ok()) return id.status();
    return repo_->Delete(req->name());
  });
}

// ---- calibrations: admin or the owning cell ----

Status CalibrationServiceImpl::GetCalibration(ServerContext* c, const v1::GetCalibrationRequest* req,
                                              v1::Calibration* resp) {
  return rpc_->Run(c, "GetCalibration", [&](const Principal& who) -> absl::Status {
    absl::StatusOr<std::string> cell = CellOfCalibration(req->name());
    if (!cell.ok()) return cell.status();
    if (absl::Status s = RequireCell(who, *cell); !s.ok()) return s;
    return Assign(repo_->Get<v1::Calibration>(req->name(), req->revision(), true), resp);
  });
}
Status CalibrationServiceImpl::ListCalibrations(ServerContext* c, const v1::ListCalibrationsRequest* req,
                                                v1::ListCalibrationsResponse* resp) {
  return rpc_->Run(c, "ListCalibrations", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->parent(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->parent()); !s.ok()) return s;
    if (absl::StatusOr<v1::Cell> cell = repo_->Get<v1::Cell>(req->parent(), 0, false); !cell.ok()) {
      return cell.status();
    }
    return AssignPage(repo_->List<v1::Calibration>(req->parent(), req->page_size(), req->page_token(), true),
                      resp->mutable_calibrations(), resp->mutable_next_page_token());
  });
}
Status CalibrationServiceImpl::CreateCalibration(ServerContext* c, const v1::CreateCalibrationRequest* req,
                                                 v1::Calibration* resp) {
  return rpc_->Run(c, "CreateCalibration", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->parent(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->parent()); !s.ok()) return s;
    if (absl::Status s = ValidateId(req->calibration_id(), "calibration_id"); !s.ok()) return s;
    const std::string name = absl::StrCat(req->parent(), "/calibrations/", req->calibration_id());
    return Assign(repo_->Create(req->calibration(), name, req->parent()), resp);
  });
}
Status CalibrationServiceImpl::UpdateCalibration(ServerContext* c, const v1::UpdateCalibrationRequest* req,
                                                 v1::Calibration* resp) {
  return rpc_->Run(c, "UpdateCalibration", [&](const Principal& who) -> absl::Status {
    absl::StatusOr<std::string> cell = CellOfCalibration(req->calibration().name());
    if (!cell.ok()) return cell.status();
    if (absl::Status s = RequireCell(who, *cell); !s.ok()) return s;
    return Assign(repo_->Update(req->calibration(), req->update_mask()), resp);
  });
}
Status CalibrationServiceImpl::DeleteCalibration(ServerContext* c, const v1::DeleteCalibrationRequest* req, Empty*) {
  return rpc_->Run(c, "DeleteCalibration", [&](const Principal& who) -> absl::Status {
    absl::StatusOr<std::string> cell = CellOfCalibration(req->name());
    if (!cell.ok()) return cell.status();
    if (absl::Status s = RequireCell(who, *cell); !s.ok()) return s;
    return repo_->Delete(req->name());
  });
}

Status CalibrationServiceImpl::SolveHomography(ServerContext* c, const v1::SolveHomographyRequest* req,
                                               v1::Calibration* resp) {
  return rpc_->Run(c, "SolveHomography", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->parent(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->parent()); !s.ok()) return s;
    if (absl::Status s = ValidateId(req->calibration_id(), "calibration_id"); !s.ok()) return s;
    if (!std::isfinite(req->plane_z_m())) return absl::InvalidArgumentError("plane_z_m is NaN or Inf");
    absl::StatusOr<HomographyFit> fit;
    if (req->has_checkerboard()) {
      const v1::CheckerboardTarget& board = req->checkerboard();
      if (board.outer_corners_size() != 4) {
        return absl::InvalidArgumentError(
            "checkerboard.outer_corners needs 4 robot positions: upper left, upper right, bottom left, bottom right");
      }
      if (board.inner_corners_x() < 2 || board.inner_corners_y() < 2) {
        return absl::InvalidArgumentError("checkerboard.inner_corners_x/y must be >= 2");
      }
      absl::StatusOr<cv::Mat> gray = DecodeGrayImage(board.image(), GrayImageEncoding::kAuto);
      if (!gray.ok()) return absl::InvalidArgumentError(absl::StrCat("checkerboard.image: ", gray.status().message()));
      std::array<cv::Point2d, 4> p_W;
      for (int i = 0; i < 4; ++i) {
        p_W[i] = cv::Point2d(board.outer_corners(i).x_mm(), board.outer_corners(i).y_mm()) * 1e-3;
      }
      fit = SolveHomographyFromCheckerboard(*gray, cv::Size(board.inner_corners_x(), board.inner_corners_y()), p_W,
                                            board.square_size_mm() * 1e-3);
    } else {
      std::vector<PlanePointPair> pairs;
      for (const v1::PixelToPlanePair& p : req->pairs()) {
        pairs.push_back({cv::Point2d(p.u_px(), p.v_px()), cv::Point2d(p.x_mm(), p.y_mm()) * 1e-3});
      }
      fit = binpick::SolveHomography(pairs);
    }
    if (!fit.ok()) return fit.status();
    v1::Calibration calibration;
    calibration.set_kind(v1::CALIBRATION_KIND_HOMOGRAPHY);
    calibration.set_active(!req->leave_inactive());
    for (int i = 0; i < 9; ++i) calibration.add_h_wi(fit->H_WI(i / 3, i % 3));
    calibration.set_plane_z_m(req->plane_z_m());
    int inliers = 0;
    for (size_t i = 0; i < fit->residuals_m.size(); ++i) {
      calibration.add_residuals_mm(fit->residuals_m[i] * 1e3);
      inliers += (i < fit->inliers.size() && fit->inliers[i]) ? 1 : 0;
    }
    calibration.set_inlier_count(inliers);
    calibration.set_rms_mm(fit->rms_m * 1e3);
    calibration.set_note(req->note().empty() ? absl::StrCat("solved with ", fit->method)
                                             : absl::StrCat(req->note(), " (solved with ", fit->method, ")"));
    const std::string name = absl::StrCat(req->parent(), "/calibrations/", req->calibration_id());
    return Assign(repo_->Create(calibration, name, req->parent()), resp);
  });
}

Status CalibrationServiceImpl::SolveSensorToWorld(ServerContext* c, const v1::SolveSensorToWorldRequest* req,
                                                  v1::Calibration* resp) {
  return rpc_->Run(c, "SolveSensorToWorld", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(req->parent(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, req->parent()); !s.ok()) return s;
    if (absl::Status s = ValidateId(req->calibration_id(), "calibration_id"); !s.ok()) return s;
    absl::StatusOr<SensorToWorldSolution> solution = SolveSensorToWorldRequestX(*req);
    if (!solution.ok()) return solution.status();
    v1::Calibration calibration;
    calibration.set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
    calibration.set_active(!req->leave_inactive());
    *calibration.mutable_x_ws() = PoseToProto(solution->X_WS);
    for (double r : solution->residuals_m) calibration.add_residuals_mm(r >= 0 ? r * 1e3 : -1.0);
    if (solution->X_SP) *calibration.mutable_x_sp() = PoseToProto(*solution->X_SP);
    calibration.set_rms_mm(solution->rms_m * 1e3);
    calibration.set_inlier_count(solution->inliers);
    calibration.set_note(req->note().empty() ? absl::StrCat("solved with ", solution->method)
                                             : absl::StrCat(req->note(), " (solved with ", solution->method, ")"));
    const std::string name = absl::StrCat(req->parent(), "/calibrations/", req->calibration_id());
    return Assign(repo_->Create(calibration, name, req->parent()), resp);
  });
}

Status CalibrationServiceImpl::VerifySensorToWorld(ServerContext* c, const v1::VerifySensorToWorldRequest* req,
                                                   v1::CalibrationDrift* resp) {
  return rpc_->Run(c, "VerifySensorToWorld", [&](const Principal& who) -> absl::Status {
    const v1::SolveSensorToWorldRequest& m = req->measurement();
    if (absl::StatusOr<std::string> id = IdOf(m.parent(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, m.parent()); !s.ok()) return s;
    absl::StatusOr<v1::Cell> cell = repo_->Get<v1::Cell>(m.parent(), 0, false);
    if (!cell.ok()) return cell.status();
    absl::StatusOr<v1::Calibration> active = ActiveSensorToWorldCalibration(*repo_, m.parent());
    if (!active.ok()) return active.status();
    absl::StatusOr<SensorToWorldMapping> mapping = SensorToWorldMappingFromCalibration(*active);
    if (!mapping.ok()) return mapping.status();
    const Eigen::Isometry3d* X_WS_active = &mapping->X_WS();  // per-area: its global transform
    absl::StatusOr<SensorToWorldSolution> solution = SolveSensorToWorldRequestX(m);
    if (!solution.ok()) return solution.status();
    absl::StatusOr<std::optional<CellBin>> bin = CellBinFromProto(*cell);
    if (!bin.ok()) return bin.status();
    const WorkingVolume volume = DriftWorkingVolume(*bin, *X_WS_active);
    absl::StatusOr<CalibrationDrift> drift = MeasureCalibrationDrift(*X_WS_active, solution->X_WS, volume);
    if (!drift.ok()) return drift.status();
    resp->set_calibration(active->name());
    resp->set_calibration_revision(active->revision());
    resp->set_translation_mm(drift->translation_m * 1e3);
    resp->set_rotation_deg(drift->rotation_rad * 180.0 / M_PI);
    resp->set_max_displacement_mm(drift->max_displacement_m * 1e3);
    resp->set_alarm(drift->alarm);
    resp->set_rms_mm(solution->rms_m * 1e3);
    // The last verdict per cell, for the web console's overview; a verdict the store could not keep is an error
    // (the caller retries), so the page never shows an older verdict than the caller saw.
    return repo_->store()->RecordDriftVerdict({m.parent(), active->name(), active->revision(), drift->translation_m,
                                               drift->rotation_rad, drift->max_displacement_m, solution->rms_m,
                                               drift->alarm});
  });
}

}  // namespace binpick::server
