#include "server/pick_convert.h"

#include <cmath>

#include <google/protobuf/util/time_util.h>

#include "absl/strings/str_cat.h"
#include "engine/cloud/depth_image_cloud.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/geometry/angles.h"
#include "engine/recognition2d/gray_image_decode.h"
#include "server/proto_convert.h"
#include "server/sensor_to_world_mapping.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;

GrayImageEncoding EncodingOf(v1::ImageEncoding e) {
  switch (e) {
    case v1::IMAGE_ENCODING_PNG: return GrayImageEncoding::kPng;
    case v1::IMAGE_ENCODING_JPEG: return GrayImageEncoding::kJpeg;
    case v1::IMAGE_ENCODING_GRAY8: return GrayImageEncoding::kGray8;
    default: return GrayImageEncoding::kAuto;
  }
}

v1::PickStatus StatusOf(PickStatus s) {
  switch (s) {
    case PickStatus::kGraspsFound: return v1::PICK_STATUS_GRASPS_FOUND;
    case PickStatus::kNoParts: return v1::PICK_STATUS_NO_PARTS;
    case PickStatus::kNotPickable: return v1::PICK_STATUS_NOT_PICKABLE;
    case PickStatus::kPoorImage: return v1::PICK_STATUS_POOR_IMAGE;
    default: return v1::PICK_STATUS_UNSPECIFIED;
  }
}

// The engine's reasons are numbered as the API's (engine/pick/pick_result.h); checked value by value.
v1::RejectionReason ReasonOf(PickRejectionReason r) {
  const int value = static_cast<int>(r);
  return v1::RejectionReason_IsValid(value) ? static_cast<v1::RejectionReason>(value)
                                            : v1::REJECTION_REASON_UNSPECIFIED;
}

void DetectionToProto(const PickDetection& d, int id, v1::Detection* out) {
  out->set_id(id);
  *out->mutable_x_wo() = PoseToProto(d.X_WO);
  out->set_score(d.score);
  out->set_mirrored(d.mirrored);
  if (d.pose_I) {
    out->add_origin_px(d.pose_I->p_I.x);
    out->add_origin_px(d.pose_I->p_I.y);
    out->set_angle_image_deg(d.pose_I->angle_rad * kRadToDeg);
  }
  out->set_yaw_deg(d.yaw_rad * kRadToDeg);
  out->set_fit_rms_mm(d.fit_rms_m * 1e3);
  out->set_inlier_fraction(d.inlier_fraction);
  out->set_visible_fraction(d.visible_fraction);
  out->set_p_value(d.p_value);
}

void GraspToProto(const PickGrasp& g, int rank, v1::Grasp* out) {
  out->set_rank(rank);
  out->set_detection_id(g.detection_id);
  out->set_grasp_point(g.grasp_point);
  *out->mutable_x_wt() = PoseToProto(g.X_WT);
  out->set_score(g.score);
  out->set_wrist_yaw_deg(g.wrist_yaw_rad * kRadToDeg);
  out->set_tilt_deg(g.tilt_rad * kRadToDeg);
  out->set_clearance_mm(std::isfinite(g.clearance_m) ? g.clearance_m * 1e3 : 0.0);  // 0 = not measured
  for (int k : g.independent_of_detections) out->add_independent_of_detections(k);
}

void RejectionToProto(const PickRejection& r, v1::Rejection* out) {
  out->set_reason(ReasonOf(r.reason));
  out->set_message(r.message);
  out->set_detection_id(r.detection_id);
  if (r.centre_I) {
    out->add_center_px(r.centre_I->x);
    out->add_center_px(r.centre_I->y);
  }
  out->set_grasp_point(r.grasp_point);
  if (r.X_WT) *out->mutable_x_wt() = PoseToProto(*r.X_WT);
}

void ImageQualityToProto(const ImageQuality& q, v1::ImageQuality* quality) {
  quality->set_mean_level(q.mean_level);
  quality->set_contrast_levels(q.contrast_levels);
  quality->set_noise_levels(q.noise_levels);
  quality->set_illumination_unevenness(q.illumination_unevenness);
  quality->set_background_flattened(q.background_flattened);
  quality->set_threshold_level(q.threshold_level);
  quality->set_foreground_fraction(q.foreground_fraction);
  quality->set_best_agreement(q.best_agreement);
  quality->set_verdict(ImageVerdictName(q.verdict));
}

absl::StatusOr<DecodedCloud> DecodeDepthImage(const v1::DepthImage& d) {
  absl::StatusOr<cv::Mat> depth = DecodeDepthImage16(d.data(), d.raw_uint16(), d.width_px(), d.height_px());
  if (!depth.ok()) return depth.status();
  PinholeCamera camera;
  camera.width_px = depth->cols;
  camera.height_px = depth->rows;
  camera.fx_px = d.fx_px();
  camera.fy_px = d.fy_px();
  camera.cx_px = d.cx_px();
  camera.cy_px = d.cy_px();
  if (absl::Status s = ValidatePinholeCamera(camera); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("depth_image intrinsics: ", s.message()));
  }
  if (!(d.depth_scale_m() > 0) || !std::isfinite(d.depth_scale_m())) {
    return absl::InvalidArgumentError("depth_image.depth_scale_m must be > 0 (e.g. 0.001 for millimetre steps)");
  }
  absl::StatusOr<PointCloud> cloud_S = DepthImageToCloud(*depth, d.depth_scale_m(), camera);
  if (!cloud_S.ok()) return cloud_S.status();
  return DecodedCloud{std::move(*cloud_S), false, camera};
}

}  // namespace

absl::StatusOr<DecodedCloud> DecodeRequestCloud(const v1::PlanPicksRequest& request) {
  if (!request.has_cloud()) return DecodeDepthImage(request.depth_image());
  const v1::PointCloud& c = request.cloud();
  absl::StatusOr<PointCloud> cloud = UnpackXyzCloud(c.points_xyz_f32(), c.normals_xyz_f32(), MetresPerUnit(c.unit()),
                                                    c.width_px(), c.height_px());
  if (!cloud.ok()) return absl::Status(cloud.status().code(), absl::StrCat("cloud: ", cloud.status().message()));
  return DecodedCloud{std::move(*cloud), c.in_world(), std::nullopt};
}

absl::StatusOr<cv::Mat> DecodeRequestImage(const v1::Image& image) {
  absl::StatusOr<cv::Mat> gray =
      DecodeGrayImage(image.data(), EncodingOf(image.encoding()), image.width_px(), image.height_px());
  if (!gray.ok()) return absl::Status(gray.status().code(), absl::StrCat("image: ", gray.status().message()));
  return gray;
}

absl::StatusOr<std::optional<CellBin>> CellBinFromProto(const v1::Cell& cell) {
  if (cell.bin().inner_size_m_size() != 3) return std::nullopt;
  absl::StatusOr<Eigen::Isometry3d> X_WB = PoseFromProto(cell.bin().x_wb(), "bin.X_WB");
  if (!X_WB.ok()) return X_WB.status();
  const auto& size = cell.bin().inner_size_m();
  return CellBin(*X_WB, Eigen::Vector3d(size[0], size[1], size[2]), cell.bin().wall_thickness_m());
}

absl::StatusOr<PickCell> PickCellFromProto(const v1::Cell& cell, const v1::Calibration& calibration,
                                           bool image_input, const v1::Pose* x_we) {
  PickCell out;
  absl::StatusOr<std::optional<CellBin>> bin = CellBinFromProto(cell);
  if (!bin.ok()) return bin.status();
  out.bin = *std::move(bin);
  if (cell.max_tilt_deg() > 0) out.max_tilt_rad = cell.max_tilt_deg() / kRadToDeg;
  const v1::ImageRect& roi = cell.roi().image_rect();
  out.roi_px = cv::Rect(roi.x_px(), roi.y_px(), roi.width_px(), roi.height_px());
  if (image_input) {
    out.H_WI = HomographyFromCalibration(calibration);
    out.plane_z_m = calibration.plane_z_m();
    return out;
  }
  absl::StatusOr<SensorToWorldMapping> s2w = SensorToWorldMappingForScan(calibration, x_we);
  if (!s2w.ok()) return s2w.status();
  out.sensor_to_world = std::move(*s2w);
  return out;
}

absl::StatusOr<PickGripper> PickGripperFromProto(const v1::Gripper& gripper) {
  PickGripper out;
  absl::StatusOr<Eigen::Isometry3d> X_GT = PoseFromProto(gripper.x_gt(), "gripper.X_GT");
  if (!X_GT.ok()) return X_GT.status();
  out.X_GT = *X_GT;
  if (gripper.kind() == v1::GRIPPER_KIND_VACUUM) out.suction_cup_diameter_m = gripper.cup_diameter_m();
  return out;
}

std::vector<RecentFailure> RecentFailuresFromStore(const std::vector<store::PickOutcome>& outcomes) {
  std::vector<RecentFailure> failures;
  for (const store::PickOutcome& f : outcomes) {
    failures.push_back({f.part, f.grasp_point, Eigen::Vector3d(f.x_m, f.y_m, f.z_m), f.time_us, f.reason});
  }
  return failures;
}

void PickResultToProto(const PickResult& result, v1::PlanPicksResponse* response) {
  response->set_status(StatusOf(result.status));
  response->set_frame(result.frame == PickFrame::kSensor ? "S" : "W");
  for (size_t i = 0; i < result.detections.size(); ++i) {
    DetectionToProto(result.detections[i], static_cast<int>(i), response->add_detections());
  }
  for (size_t r = 0; r < result.grasps.size(); ++r) {
    GraspToProto(result.grasps[r], static_cast<int>(r) + 1, response->add_grasps());
  }
  for (const PickRejection& r : result.rejections) RejectionToProto(r, response->add_rejections());
  if (result.image_quality) ImageQualityToProto(*result.image_quality, response->mutable_image_quality());
  if (result.unexplained_points) response->set_unexplained_points(*result.unexplained_points);
  response->set_budget_exhausted(result.budget_exhausted);
  response->set_budget_exhausted_stage(result.budget_exhausted_stage);
  response->set_estimated_support_planes(result.estimated_support_planes);
  response->set_debug_png(result.debug_png);
}

void StageTimingsToProto(const std::vector<PickStageTiming>& timings, v1::PlanPicksResponse* response) {
  for (const PickStageTiming& t : timings) {
    v1::StageTiming* out = response->add_timings();
    out->set_stage(t.stage);
    *out->mutable_duration() =
        google::protobuf::util::TimeUtil::NanosecondsToDuration(static_cast<int64_t>(std::llround(t.seconds * 1e9)));
  }
}

}  // namespace binpick::server
