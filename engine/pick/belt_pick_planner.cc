#include "engine/pick/belt_pick_planner.h"

#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/grasp/grasp_candidates.h"
#include "engine/pick/belt_gripper_footprint.h"
#include "engine/pick/belt_grasp_filter.h"
#include "engine/pick/belt_neighbour_filter.h"
#include "engine/pick/independent_detections.h"
#include "engine/pick/planar_pose.h"
#include "engine/render/debug_overlay_2d.h"

namespace binpick {
namespace {

// Grasps drawn in the debug picture at most.
constexpr size_t kMaxDrawnGrasps = 12;

void AddDetectorTimings(const StageTimings& t, PickStageClock* clock) {
  clock->Add("detect.normalise", t.normalise_s);
  clock->Add("detect.threshold", t.threshold_s);
  clock->Add("detect.contours", t.contours_s);
  clock->Add("detect.match", t.match_s);
}

PickDetection BeltDetection(const PlanarDetection& d, double plane_z_m) {
  PickDetection out;
  out.X_WO = PlanarPose(d.pose_W, plane_z_m, d.mirrored);
  out.score = d.score;
  out.fit_rms_m = d.fit_rms_m;
  out.pose_I = d.pose_I;
  out.yaw_rad = d.pose_W.yaw_rad;
  out.mirrored = d.mirrored;
  return out;
}

PickRejectionReason ReasonOf(BlobRejectionReason r) {
  switch (r) {
    case BlobRejectionReason::kTouchesBorder: return PickRejectionReason::kTouchesBorder;
    case BlobRejectionReason::kAreaMismatch: return PickRejectionReason::kAreaMismatch;
    case BlobRejectionReason::kShapeMismatch: return PickRejectionReason::kShapeMismatch;
    case BlobRejectionReason::kLowAgreement: return PickRejectionReason::kLowAgreement;
    case BlobRejectionReason::kOverLimit: return PickRejectionReason::kOverLimit;
    case BlobRejectionReason::kTouchingParts: return PickRejectionReason::kTouchingParts;
    case BlobRejectionReason::kOverlappingParts: return PickRejectionReason::kOverlappingParts;
    case BlobRejectionReason::kUnknownObject: return PickRejectionReason::kUnknownObject;
    default: return PickRejectionReason::kUnspecified;
  }
}

// The detections that stay valid after `picked` is taken: every other part, but those in its blob (touching).
std::vector<int> IndependentOf(const PlanarDetectionResult& found, int picked) {
  std::vector<int> out;
  for (int i : IndependentDetectionsOnBelt(static_cast<int>(found.detections.size()), picked)) {
    const int blob = found.detections[picked].blob_id;
    if (blob < 0 || found.detections[i].blob_id != blob) out.push_back(i);
  }
  return out;
}

void AddBeltGrasps(const std::vector<GraspCandidate>& kept, const std::vector<GraspPointModel>& grasp_points,
                   const PlanarDetectionResult& found, PickResult* result) {
  for (const GraspCandidate& c : kept) {
    PickGrasp g;
    g.detection_id = c.instance;
    g.grasp_point = grasp_points[c.grasp_point].name;
    g.X_WT = c.X_WT;
    g.score = c.score;
    g.wrist_yaw_rad = c.wrist_yaw_rad;
    g.tilt_rad = ApproachTiltRad(c.X_WT);
    g.independent_of_detections = IndependentOf(found, c.instance);
    result->grasps.push_back(std::move(g));
  }
}

void AddBlobRejections(const std::vector<BlobRejection>& blobs, PickResult* result) {
  for (const BlobRejection& b : blobs) {
    PickRejection out;
    out.reason = ReasonOf(b.reason);
    out.message = b.message;
    out.centre_I = b.centre_I;
    result->rejections.push_back(std::move(out));
  }
}

// The annotated image: parts, the first kMaxDrawnGrasps grasps (TCP mapped back into the image), rejected blobs.
absl::StatusOr<std::string> BeltDebugPng(const cv::Mat& gray, const PlanarDetectionResult& found,
                                         const PickResult& result, const cv::Matx33d& H_WI,
                                         const std::string& part_name) {
  DebugOverlay2d overlay;
  for (size_t i = 0; i < found.detections.size(); ++i) {
    const PlanarDetection& d = found.detections[i];
    overlay.parts.push_back({static_cast<int>(i), d.contour_I, d.rect_I, d.pose_I, d.pose_W.yaw_rad * kRadToDeg,
                             d.score});
  }
  for (size_t r = 0; r < result.grasps.size() && r < kMaxDrawnGrasps; ++r) {
    const Eigen::Isometry3d& X_WT = result.grasps[r].X_WT;
    const Eigen::Vector3d x_T_W = X_WT.rotation().col(0);
    const PlanePose2d tcp{X_WT.translation().x(), X_WT.translation().y(), std::atan2(x_T_W.y(), x_T_W.x())};
    absl::StatusOr<ImagePose2d> tcp_I = MapPlanePoseToImage(H_WI, tcp);
    if (tcp_I.ok()) overlay.grasps.push_back({static_cast<int>(r) + 1, *tcp_I, result.grasps[r].grasp_point});
  }
  for (const BlobRejection& b : found.rejections) {
    overlay.rejected.push_back({b.centre_I, BlobRejectionReasonName(b.reason)});
  }
  overlay.caption = absl::StrCat(part_name, "  ", found.detections.size(), " found, ", result.grasps.size(),
                                 " grasps, image ", ImageVerdictName(found.quality.verdict));
  return RenderDebugOverlay2dPng(gray, overlay);
}

}  // namespace

PlanarDetectionParams PlanarDetectionParamsForPick(const cv::Rect& roi_px, bool two_sided, int max_detections) {
  PlanarDetectionParams params;
  if (roi_px.width > 0 && roi_px.height > 0) params.roi_px = roi_px;
  params.allow_mirrored = two_sided;
  params.max_detections = max_detections > 0 ? max_detections : kDefaultBeltDetections;
  return params;
}

PickStatus BeltPickStatus(bool has_grasps, bool has_parts, ImageVerdict verdict) {
  if (has_grasps) return PickStatus::kGraspsFound;
  // Parts, or part-like foreground (a cut part, touching or overlapping parts, an unknown object): not empty.
  if (has_parts || verdict == ImageVerdict::kForegroundNotParts) return PickStatus::kNotPickable;
  if (verdict == ImageVerdict::kTooDark || verdict == ImageVerdict::kLowContrast) return PickStatus::kPoorImage;
  return PickStatus::kNoParts;
}

absl::StatusOr<PickResult> PlanBeltPicks(const PickRequest& request, PickStageClock* clock) {
  if (request.scene.gray == nullptr || request.part.detector == nullptr || !request.cell.has_value()) {
    return absl::InvalidArgumentError("a 2D pick needs the gray image, the part's planar detector and a cell");
  }
  const PickCell& cell = *request.cell;
  const PickPart& part = request.part;
  absl::StatusOr<PlanarDetectionResult> found = part.detector->Detect(*request.scene.gray, cell.H_WI);
  if (!found.ok()) return found.status();
  AddDetectorTimings(found->timings, clock);
  if (absl::Status s = clock->Done("detect"); !s.ok()) return s;

  PickResult result;
  std::vector<InstancePose> instances;
  for (const PlanarDetection& d : found->detections) {
    result.detections.push_back(BeltDetection(d, cell.plane_z_m));
    instances.push_back({result.detections.back().X_WO, d.score});
  }
  const std::vector<GraspCandidate> ranked = RankGraspCandidates(instances, part.grasp_points, request.gripper.X_GT);
  BeltGraspFilterResult filtered =
      FilterBeltGrasps(ranked, part.grasp_points, cell.max_tilt_rad.value_or(kDefaultMaxTiltRad), part.name,
                       request.recent_failures, request.now_us);
  result.rejections = std::move(filtered.rejections);
  const std::vector<cv::Point2d> footprint_T =
      request.gripper.model != nullptr
          ? BeltGripperFootprintT(request.gripper.model->collision_mesh_B(), kBeltFootprintSlabM)
          : std::vector<cv::Point2d>{};
  BeltNeighbourFilterResult clear = FilterBeltNeighbours(filtered.kept, part.grasp_points, *found,
                                                         part.detector->outline_O(), footprint_T, cell.H_WI);
  for (PickRejection& r : clear.rejections) result.rejections.push_back(std::move(r));
  AddBeltGrasps(clear.kept, part.grasp_points, *found, &result);
  AddBlobRejections(found->rejections, &result);
  if (!instances.empty() && part.grasp_points.empty()) {
    PickRejection none;
    none.reason = PickRejectionReason::kNoGraspPoints;
    none.message = absl::StrCat(part.name, " defines no grasp points: add them with binpick parts update --grasps");
    result.rejections.push_back(std::move(none));
  }
  result.image_quality = found->quality;
  result.status = BeltPickStatus(!result.grasps.empty(), !instances.empty(), found->quality.verdict);
  if (absl::Status s = clock->Done("grasps"); !s.ok()) return s;

  if (request.options.debug_png) {
    absl::StatusOr<std::string> png = BeltDebugPng(*request.scene.gray, *found, result, cell.H_WI, part.name);
    if (!png.ok()) return png.status();
    result.debug_png = std::move(*png);
    if (absl::Status s = clock->Done("debug_png"); !s.ok()) return s;
  }
  return result;
}

}  // namespace binpick
