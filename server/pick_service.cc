#include "server/pick_service.h"

#include <chrono>
#include <algorithm>
#include <cmath>

#include <google/protobuf/util/time_util.h>

#include "absl/strings/str_cat.h"
#include "engine/grasp/grasp_candidates.h"
#include "engine/recognition2d/gray_image_decode.h"
#include "engine/render/debug_overlay_2d.h"
#include "server/pick_stages.h"
#include "server/proto_convert.h"
#include "server/resource_validation.h"
#include "server/sensor_to_world_mapping.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;
using Clock = std::chrono::steady_clock;

constexpr double kRadToDeg = 180.0 / M_PI;

}  // namespace

namespace {

GrayImageEncoding EncodingOf(v1::ImageEncoding e) {
  switch (e) {
    case v1::IMAGE_ENCODING_PNG: return GrayImageEncoding::kPng;
    case v1::IMAGE_ENCODING_JPEG: return GrayImageEncoding::kJpeg;
    case v1::IMAGE_ENCODING_GRAY8: return GrayImageEncoding::kGray8;
    default: return GrayImageEncoding::kAuto;
  }
}

v1::RejectionReason ReasonOf(BlobRejectionReason r) {
  switch (r) {
    case BlobRejectionReason::kTouchesBorder: return v1::REJECTION_REASON_TOUCHES_BORDER;
    case BlobRejectionReason::kAreaMismatch: return v1::REJECTION_REASON_AREA_MISMATCH;
    case BlobRejectionReason::kShapeMismatch: return v1::REJECTION_REASON_SHAPE_MISMATCH;
    case BlobRejectionReason::kLowAgreement: return v1::REJECTION_REASON_LOW_AGREEMENT;
    case BlobRejectionReason::kOverLimit: return v1::REJECTION_REASON_OVER_LIMIT;
    default: return v1::REJECTION_REASON_UNSPECIFIED;
  }
}

// X_WO of a part lying on the plane z = plane_z_m: yaw about world Z, turned over about O's X when mirrored.
Eigen::Isometry3d PlanarPose(const PlanePose2d& pose_W, double plane_z_m, bool mirrored) {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = Eigen::Vector3d(pose_W.x_m, pose_W.y_m, plane_z_m);
  X_WO.linear() = Eigen::AngleAxisd(pose_W.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (mirrored) X_WO.linear() = X_WO.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return X_WO;
}

}  // namespace

absl::StatusOr<v1::Calibration> ActiveCalibration(const ResourceRepository& repo, const std::string& cell,
                                                  v1::CalibrationKind kind) {
  std::string token;
  do {
    absl::StatusOr<Page<v1::Calibration>> page = repo.List<v1::Calibration>(cell, 1000, token, true);
    if (!page.ok()) return page.status();
    for (v1::Calibration& c : page->items) {
      if (c.active() && c.kind() == kind) return std::move(c);
    }
    token = page->next_page_token;
  } while (!token.empty());
  return absl::FailedPreconditionError(absl::StrCat(
      cell, " has no active ", v1::CalibrationKind_Name(kind), " calibration: ",
      kind == v1::CALIBRATION_KIND_HOMOGRAPHY ? "run 'binpick calibrate homography --cell ... --pairs pairs.csv'"
                                              : "create one with binpick calibrations create"));
}

grpc::Status PickServiceImpl::PlanPicks(grpc::ServerContext* context, const v1::PlanPicksRequest* request,
                                        v1::PlanPicksResponse* response) {
  return rpc_->Run(context, "PlanPicks",
                   [&](const Principal& who) { return Plan(context, who, *request, response); });
}

absl::Status PickServiceImpl::Plan(grpc::ServerContext* context, const Principal& who,
                                   const v1::PlanPicksRequest& request, v1::PlanPicksResponse* response) {
  PickStages stages(context, response);
  if (request.input_case() == v1::PlanPicksRequest::INPUT_NOT_SET) {
    return absl::InvalidArgumentError("PlanPicks needs an input: image, cloud or depth_image");
  }
  const bool image_input = request.input_case() == v1::PlanPicksRequest::kImage;
  if (image_input && request.cell().empty()) {
    return absl::InvalidArgumentError(
        "cell is required for an image: its HOMOGRAPHY calibration maps pixels to robot coordinates");
  }
  if (request.max_detections() < 0 || request.max_detections() > 100) {
    return absl::InvalidArgumentError("max_detections must be 0..100 (0 = 8 for images, 4 for clouds)");
  }
  std::optional<v1::Cell> cell;
  if (!request.cell().empty()) {
    if (absl::StatusOr<std::string> id = IdOf(request.cell(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, request.cell()); !s.ok()) return s;
    absl::StatusOr<v1::Cell> got = repo_->Get<v1::Cell>(request.cell(), 0, false);
    if (!got.ok()) return got.status();
    cell = std::move(*got);
  }
  const std::string part_name = !request.part().empty() ? request.part() : cell ? cell->default_part() : "";
  if (part_name.empty()) {
    return absl::InvalidArgumentError(cell ? absl::StrCat("name a part: the request has none and ", cell->name(),
                                                          " has no default_part")
                                           : std::string("name a part"));
  }
  absl::StatusOr<v1::Part> part = repo_->Get<v1::Part>(part_name, 0, false);
  if (!part.ok()) return part.status();
  Eigen::Isometry3d X_GT = Eigen::Isometry3d::Identity();
  std::optional<v1::Gripper> gripper;
  const std::string gripper_name =
      !request.gripper().empty() ? request.gripper() : cell ? cell->default_gripper() : "";
  if (!gripper_name.empty()) {
    absl::StatusOr<v1::Gripper> got = repo_->Get<v1::Gripper>(gripper_name, 0, false);
    if (!got.ok()) return got.status();
    absl::StatusOr<Eigen::Isometry3d> X = PoseFromProto(got->x_gt(), "gripper.X_GT");
    if (!X.ok()) return X.status();
    X_GT = *X;
    response->set_gripper(got->name());
    response->set_gripper_revision(got->revision());
    gripper = std::move(*got);
  }
  // Images need the cell's homography; clouds in S need its sensor->world calibration when a cell is named.
  std::optional<v1::Calibration> calibration;
  if (cell) {
    // Clouds: the active SENSOR_TO_WORLD calibration, or the active PER_AREA one when it is newer.
    absl::StatusOr<v1::Calibration> got = image_input
                                              ? ActiveCalibration(*repo_, cell->name(), v1::CALIBRATION_KIND_HOMOGRAPHY)
                                              : ActiveSensorToWorldCalibration(*repo_, cell->name());
    if (!got.ok()) return got.status();
    calibration = std::move(*got);
    response->set_calibration(calibration->name());
    response->set_calibration_revision(calibration->revision());
  }
  response->set_part(part->name());
  response->set_part_revision(part->revision());
  response->set_frame(cell ? "W" : "S");
  if (absl::Status s = stages.Done("resolve"); !s.ok()) return s;
  if (!image_input) {
    // 3D: the first kDefaultDetections parts are found fast. When the request leaves the number open and none of
    // them is pickable (all tilted, all buried), 3x as many are looked at before the reply says "not pickable".
    constexpr int kDefaultDetections = 4;
    const int first = request.max_detections() > 0 ? request.max_detections() : kDefaultDetections;
    const v1::PlanPicksResponse header = *response;
    absl::Status s = Plan3d(request, cell ? &*cell : nullptr, *part, gripper ? &*gripper : nullptr, X_GT,
                            calibration ? &*calibration : nullptr, first, stages, response);
    if (!s.ok() || request.max_detections() > 0 || response->status() != v1::PICK_STATUS_NOT_PICKABLE ||
        response->detections_size() < kDefaultDetections) {
      return s;
    }
    v1::PlanPicksResponse wider = header;
    if (!stages.Done("widen").ok()) return absl::OkStatus();  // out of time: the first answer stands
    s = Plan3d(request, cell ? &*cell : nullptr, *part, gripper ? &*gripper : nullptr, X_GT,
               calibration ? &*calibration : nullptr, 3 * kDefaultDetections, stages, &wider);
    if (!s.ok()) return absl::OkStatus();  // e.g. the deadline passed during the second look: keep the first
    *wider.mutable_timings() = response->timings();  // stages records both looks into *response
    *response = std::move(wider);
    return absl::OkStatus();
  }

  const v1::Image& image = request.image();
  absl::StatusOr<cv::Mat> gray =
      DecodeGrayImage(image.data(), EncodingOf(image.encoding()), image.width_px(), image.height_px());
  if (!gray.ok()) return absl::Status(gray.status().code(), absl::StrCat("image: ", gray.status().message()));
  if (absl::Status s = stages.Done("decode"); !s.ok()) return s;

  PlanarDetectionParams params;
  const v1::ImageRect& roi = cell->roi().image_rect();
  if (roi.width_px() > 0 && roi.height_px() > 0) {
    params.roi_px = cv::Rect(roi.x_px(), roi.y_px(), roi.width_px(), roi.height_px());
  }
  params.allow_mirrored = part->template_2d().two_sided();
  params.max_detections = request.max_detections() > 0 ? request.max_detections() : 8;
  absl::StatusOr<std::shared_ptr<const PlanarPartDetector>> detector = detectors_.Get(
      *part, params, [&]() { return repo_->Get<v1::Part>(part->name(), part->revision(), true); });
  if (!detector.ok()) return detector.status();
  if (absl::Status s = stages.Done("model"); !s.ok()) return s;

  const cv::Matx33d H_WI = HomographyFromCalibration(*calibration);
  absl::StatusOr<PlanarDetectionResult> found = (*detector)->Detect(*gray, H_WI);
  if (!found.ok()) return found.status();
  stages.Add("detect.normalise", std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(found->timings.normalise_s)));
  stages.Add("detect.threshold", std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(found->timings.threshold_s)));
  stages.Add("detect.contours", std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(found->timings.contours_s)));
  stages.Add("detect.match", std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(found->timings.match_s)));
  if (absl::Status s = stages.Done("detect"); !s.ok()) return s;

  // Detections -> X_WO -> grasps.
  const double plane_z_m = calibration->plane_z_m();
  std::vector<InstancePose> instances;
  for (size_t i = 0; i < found->detections.size(); ++i) {
    const PlanarDetection& d = found->detections[i];
    const Eigen::Isometry3d X_WO = PlanarPose(d.pose_W, plane_z_m, d.mirrored);
    instances.push_back({X_WO, d.score});
    v1::Detection* out = response->add_detections();
    out->set_id(static_cast<int>(i));
    *out->mutable_x_wo() = PoseToProto(X_WO);
    out->set_score(d.score);
    out->set_mirrored(d.mirrored);
    out->add_origin_px(d.pose_I.p_I.x);
    out->add_origin_px(d.pose_I.p_I.y);
    out->set_angle_image_deg(d.pose_I.angle_rad * kRadToDeg);
    out->set_yaw_deg(d.pose_W.yaw_rad * kRadToDeg);
    out->set_fit_rms_mm(d.fit_rms_m * 1e3);
  }
  absl::StatusOr<std::vector<GraspPointModel>> grasp_points = GraspPointsFromPart(*part);
  if (!grasp_points.ok()) return grasp_points.status();
  std::vector<GraspCandidate> ranked = RankGraspCandidates(instances, *grasp_points, X_GT);
  // Grasps this cell just reported as failed, at the same place, go to the rejections (the scene is the same).
  const int64_t now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                             std::chrono::system_clock::now().time_since_epoch()).count();
  absl::StatusOr<std::vector<store::PickOutcome>> failures =
      repo_->store()->RecentFailures(cell->name(), now_us - kFailureMemoryUs);
  if (!failures.ok()) return failures.status();
  // The approach (TCP +Z) must point down within the cell's tilt limit: a grasp on the face the part lies on,
  // or a steep one, is refused here as in the 3D path.
  const double max_tilt_rad = (cell->max_tilt_deg() > 0 ? cell->max_tilt_deg() : 30.0) / kRadToDeg;
  std::vector<GraspCandidate> kept;
  for (const GraspCandidate& c : ranked) {
    const std::string& name = (*grasp_points)[c.grasp_point].name;
    const double tilt_rad =
        std::acos(std::clamp(-c.X_WT.rotation().col(2).z(), -1.0, 1.0));  // angle of +Z_T from world down
    if (tilt_rad > max_tilt_rad + 1e-9) {
      v1::Rejection* out = response->add_rejections();
      out->set_reason(v1::REJECTION_REASON_TILT);
      out->set_message(absl::StrCat("grasp ", name, " of detection ", c.instance, " approaches ",
                                    tilt_rad * kRadToDeg, " deg from vertical; the cell allows ",
                                    max_tilt_rad * kRadToDeg));
      out->set_detection_id(c.instance);
      out->set_grasp_point(name);
      *out->mutable_x_wt() = PoseToProto(c.X_WT);
      continue;
    }
    const store::PickOutcome* failed = nullptr;
    for (const store::PickOutcome& f : *failures) {
      const Eigen::Vector3d p_W(f.x_m, f.y_m, f.z_m);
      if (f.part == part->name() && f.grasp_point == name && (c.X_WT.translation() - p_W).norm() < kFailureRadiusM) {
        failed = &f;
        break;
      }
    }
    if (failed == nullptr) {
      kept.push_back(c);
      continue;
    }
    v1::Rejection* out = response->add_rejections();
    out->set_reason(v1::REJECTION_REASON_RECENTLY_FAILED);
    out->set_message(absl::StrCat("grasp ", name, " of detection ", c.instance, " failed here ",
                                  (now_us - failed->time_us) / 1'000'000, " s ago (", failed->reason, ")"));
    out->set_detection_id(c.instance);
    out->set_grasp_point(name);
    *out->mutable_x_wt() = PoseToProto(c.X_WT);
  }
  ranked = std::move(kept);
  for (size_t r = 0; r < ranked.size(); ++r) {
    v1::Grasp* g = response->add_grasps();
    g->set_rank(static_cast<int>(r) + 1);
    g->set_detection_id(ranked[r].instance);
    g->set_grasp_point((*grasp_points)[ranked[r].grasp_point].name);
    *g->mutable_x_wt() = PoseToProto(ranked[r].X_WT);
    g->set_score(ranked[r].score);
    g->set_wrist_yaw_deg(ranked[r].wrist_yaw_rad * kRadToDeg);
    g->set_tilt_deg(std::acos(std::clamp(-ranked[r].X_WT.rotation().col(2).z(), -1.0, 1.0)) * kRadToDeg);
    for (size_t d = 0; d < instances.size(); ++d) {  // parts on the belt lie apart: picking one leaves the others
      if (static_cast<int>(d) != ranked[r].instance) g->add_independent_of_detections(static_cast<int>(d));
    }
  }
  for (const BlobRejection& b : found->rejections) {
    v1::Rejection* out = response->add_rejections();
    out->set_reason(ReasonOf(b.reason));
    out->set_message(b.message);
    out->set_detection_id(-1);
    out->add_center_px(b.centre_I.x);
    out->add_center_px(b.centre_I.y);
  }
  if (!instances.empty() && grasp_points->empty()) {
    v1::Rejection* out = response->add_rejections();
    out->set_reason(v1::REJECTION_REASON_NO_GRASP_POINTS);
    out->set_message(absl::StrCat(part->name(), " defines no grasp points: add them with binpick parts update --grasps"));
    out->set_detection_id(-1);
  }
  const ImageQuality& q = found->quality;
  v1::ImageQuality* quality = response->mutable_image_quality();
  quality->set_mean_level(q.mean_level);
  quality->set_contrast_levels(q.contrast_levels);
  quality->set_noise_levels(q.noise_levels);
  quality->set_illumination_unevenness(q.illumination_unevenness);
  quality->set_background_flattened(q.background_flattened);
  quality->set_threshold_level(q.threshold_level);
  quality->set_foreground_fraction(q.foreground_fraction);
  quality->set_best_agreement(q.best_agreement);
  quality->set_verdict(ImageVerdictName(q.verdict));
  if (!ranked.empty()) {
    response->set_status(v1::PICK_STATUS_GRASPS_FOUND);
  } else if (!instances.empty()) {  // parts seen, none pickable; rejected blobs alone are not parts
    response->set_status(v1::PICK_STATUS_NOT_PICKABLE);
  } else if (q.verdict == ImageVerdict::kTooDark || q.verdict == ImageVerdict::kLowContrast) {
    response->set_status(v1::PICK_STATUS_POOR_IMAGE);
  } else {
    response->set_status(v1::PICK_STATUS_NO_PARTS);
  }
  if (absl::Status s = stages.Done("grasps"); !s.ok()) return s;

  if (request.debug_png()) {
    DebugOverlay2d overlay;
    for (size_t i = 0; i < found->detections.size(); ++i) {
      const PlanarDetection& d = found->detections[i];
      overlay.parts.push_back({static_cast<int>(i), d.contour_I, d.rect_I, d.pose_I, d.pose_W.yaw_rad * kRadToDeg,
                               d.score});
    }
    for (size_t r = 0; r < ranked.size() && r < 12; ++r) {
      const Eigen::Isometry3d& X_WT = ranked[r].X_WT;
      const Eigen::Vector3d x_T_W = X_WT.rotation().col(0);
      const PlanePose2d tcp{X_WT.translation().x(), X_WT.translation().y(), std::atan2(x_T_W.y(), x_T_W.x())};
      absl::StatusOr<ImagePose2d> tcp_I = MapPlanePoseToImage(H_WI, tcp);
      if (tcp_I.ok()) {
        overlay.grasps.push_back({static_cast<int>(r) + 1, *tcp_I, (*grasp_points)[ranked[r].grasp_point].name});
      }
    }
    for (const BlobRejection& b : found->rejections) {
      overlay.rejected.push_back({b.centre_I, BlobRejectionReasonName(b.reason)});
    }
    overlay.caption = absl::StrCat(part->name(), "  ", found->detections.size(), " found, ", ranked.size(),
                                   " grasps, image ", ImageVerdictName(q.verdict));
    absl::StatusOr<std::string> png = RenderDebugOverlay2dPng(*gray, overlay);
    if (!png.ok()) return png.status();
    response->set_debug_png(std::move(*png));
    if (absl::Status s = stages.Done("debug_png"); !s.ok()) return s;
  }
  stages.Total();
  return absl::OkStatus();
}

grpc::Status PickServiceImpl::ReportPickOutcome(grpc::ServerContext* context,
                                                const v1::ReportPickOutcomeRequest* request,
                                                v1::ReportPickOutcomeResponse*) {
  return rpc_->Run(context, "ReportPickOutcome", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(request->cell(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, request->cell()); !s.ok()) return s;
    if (absl::StatusOr<std::string> id = IdOf(request->part(), "parts"); !id.ok()) return id.status();
    if (request->grasp_point().empty()) return absl::InvalidArgumentError("grasp_point is required");
    if (request->x_wt().position_m_size() == 0) return absl::InvalidArgumentError("X_WT of the executed grasp is required");
    absl::StatusOr<Eigen::Isometry3d> X_WT = PoseFromProto(request->x_wt(), "X_WT");
    if (!X_WT.ok()) return X_WT.status();
    store::PickOutcome outcome;
    outcome.cell = request->cell();
    outcome.part = request->part();
    outcome.grasp_point = request->grasp_point();
    outcome.success = request->success();
    outcome.reason = request->reason();
    outcome.x_m = X_WT->translation().x();
    outcome.y_m = X_WT->translation().y();
    outcome.z_m = X_WT->translation().z();
    return repo_->store()->RecordPickOutcome(outcome);
  });
}

grpc::Status PickServiceImpl::GetPickStats(grpc::ServerContext* context, const v1::GetPickStatsRequest* request,
                                           v1::PickStats* response) {
  return rpc_->Run(context, "GetPickStats", [&](const Principal& who) -> absl::Status {
    if (absl::StatusOr<std::string> id = IdOf(request->cell(), "cells"); !id.ok()) return id.status();
    if (absl::Status s = RequireCell(who, request->cell()); !s.ok()) return s;
    if (absl::StatusOr<v1::Cell> cell = repo_->Get<v1::Cell>(request->cell(), 0, false); !cell.ok()) {
      return cell.status();
    }
    absl::StatusOr<std::vector<store::PickOutcomeCount>> counts = repo_->store()->CountPickOutcomes(request->cell());
    if (!counts.ok()) return counts.status();
    response->set_cell(request->cell());
    int64_t attempts = 0, successes = 0;
    for (const store::PickOutcomeCount& c : *counts) {
      v1::GraspPointStats* g = response->add_grasp_points();
      g->set_part(c.part);
      g->set_grasp_point(c.grasp_point);
      g->set_attempts(c.attempts);
      g->set_successes(c.successes);
      g->set_success_rate(c.attempts > 0 ? static_cast<double>(c.successes) / c.attempts : 0.0);
      attempts += c.attempts;
      successes += c.successes;
    }
    response->set_attempts(attempts);
    response->set_successes(successes);
    response->set_success_rate(attempts > 0 ? static_cast<double>(successes) / attempts : 0.0);
    return absl::OkStatus();
  });
}

}  // namespace binpick::server
