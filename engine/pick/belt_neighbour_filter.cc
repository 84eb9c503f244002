#include "engine/pick/belt_neighbour_filter.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/pick/belt_gripper_footprint.h"

namespace binpick {
namespace {

// Margin around the grasped part's own outline that its blurred edge may fill, px; the footprint is grown by as
// much, so the check errs on the safe side of the pose and the threshold's edge.
constexpr int kOwnMarginPx = 2;
constexpr int kFootprintGrowPx = 2;

std::vector<cv::Point2d> PosedOutlineW(const std::vector<cv::Point2d>& outline_O, const PlanarDetection& d) {
  const double c = std::cos(d.pose_W.yaw_rad), s = std::sin(d.pose_W.yaw_rad);
  std::vector<cv::Point2d> out;
  for (const cv::Point2d& p : outline_O) {
    const double y = d.mirrored ? -p.y : p.y;
    out.emplace_back(d.pose_W.x_m + c * p.x - s * y, d.pose_W.y_m + s * p.x + c * y);
  }
  return out;
}

// Why a grasp on detection d at X_WT is refused, or kUnspecified when it is not; *message says why.
PickRejectionReason NeighbourVerdict(const PlanarDetectionResult& found, int d, const Eigen::Isometry3d& X_WT,
                                     const std::vector<cv::Point2d>& outline_O,
                                     const std::vector<cv::Point2d>& footprint_T, const cv::Matx33d& H_WI,
                                     std::string* message) {
  const PlanarDetection& det = found.detections[d];
  if (det.overlapped) {
    *message = absl::StrCat("detection ", d, " lies on or under another part: not offered");
    return PickRejectionReason::kOverlappingParts;
  }
  if (det.beside_unknown) {
    *message = absl::StrCat("detection ", d, " lies against an object that is not the part: not offered");
    return PickRejectionReason::kUnknownObject;
  }
  if (footprint_T.empty()) {
    if (!SharesBlob(found, d)) return PickRejectionReason::kUnspecified;
    *message = absl::StrCat("detection ", d, " touches another part and no gripper model gives the footprint to check");
    return PickRejectionReason::kFootprintCollision;
  }
  const FootprintHit hit = FootprintForeground(footprint_T, X_WT, PosedOutlineW(outline_O, det), found.foreground_roi,
                                               found.roi_px, H_WI, kOwnMarginPx, kFootprintGrowPx);
  if (hit.foreground_px >= 0 && hit.foreground_px < kFootprintHitPx) return PickRejectionReason::kUnspecified;
  *message = hit.foreground_px < 0
                 ? absl::StrCat("the gripper footprint on detection ", d, " cannot be mapped into the image")
                 : absl::StrCat("the gripper footprint covers ", hit.foreground_px,
                                " px of foreground beside detection ", d, " (a neighbouring part or object)");
  return PickRejectionReason::kFootprintCollision;
}

}  // namespace

bool SharesBlob(const PlanarDetectionResult& found, int d) {
  const int blob = found.detections[d].blob_id;
  if (blob < 0) return false;
  for (size_t i = 0; i < found.detections.size(); ++i) {
    if (static_cast<int>(i) != d && found.detections[i].blob_id == blob) return true;
  }
  return false;
}

BeltNeighbourFilterResult FilterBeltNeighbours(const std::vector<GraspCandidate>& candidates,
                                               const std::vector<GraspPointModel>& grasp_points,
                                               const PlanarDetectionResult& found,
                                               const std::vector<cv::Point2d>& outline_O,
                                               const std::vector<cv::Point2d>& footprint_T, const cv::Matx33d& H_WI) {
  BeltNeighbourFilterResult out;
  for (const GraspCandidate& c : candidates) {
    std::string message;
    const PickRejectionReason reason = NeighbourVerdict(found, c.instance, c.X_WT, outline_O, footprint_T, H_WI, &message);
    if (reason == PickRejectionReason::kUnspecified) {
      out.kept.push_back(c);
      continue;
    }
    PickRejection rejection;
    rejection.reason = reason;
    rejection.message = absl::StrCat("grasp ", grasp_points[c.grasp_point].name, ": ", message);
    rejection.detection_id = c.instance;
    rejection.grasp_point = grasp_points[c.grasp_point].name;
    rejection.X_WT = c.X_WT;
    out.rejections.push_back(std::move(rejection));
  }
  return out;
}

}  // namespace binpick
