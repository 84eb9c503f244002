#include "engine/pick/belt_neighbour_filter.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/pick/belt_gripper_footprint.h"

namespace binpick {
namespace {

// Margin around the grasped part's own outline that its blurred edge may fill, px; the footprint is grown by as
// much, so the check errs on the safe side of the pose and the threshold's edge.
constexpr int kOwnMarginPx = 2;
constexpr int kFootprintGrowPx = 2;

// The posed outlines of the parts found, and how far their outline reaches from their origin (metres).
struct FoundOutlines {
  std::vector<std::vector<cv::Point2d>> outline_W;
  double reach_m = 0.0;
};

std::vector<cv::Point2d> PosedOutlineW(const std::vector<cv::Point2d>& outline_O, const PlanarDetection& d) {
  const double c = std::cos(d.pose_W.yaw_rad), s = std::sin(d.pose_W.yaw_rad);
  std::vector<cv::Point2d> out;
  for (const cv::Point2d& p : outline_O) {
    const double y = d.mirrored ? -p.y : p.y;
    out.emplace_back(d.pose_W.x_m + c * p.x - s * y, d.pose_W.y_m + s * p.x + c * y);
  }
  return out;
}

FoundOutlines PosedOutlines(const PlanarDetectionResult& found, const std::vector<cv::Point2d>& outline_O) {
  FoundOutlines out;
  for (const cv::Point2d& p : outline_O) out.reach_m = std::max(out.reach_m, std::hypot(p.x, p.y));
  for (const PlanarDetection& det : found.detections) out.outline_W.push_back(PosedOutlineW(outline_O, det));
  return out;
}

// The first other part found (index != d) that the footprint at X_WT comes nearer than kNeighbourClearanceM, or -1;
// *gap_m: its distance.
int NearestNeighbourHit(const std::vector<cv::Point2d>& footprint_W, const PlanarDetectionResult& found, int d,
                        const FoundOutlines& outlines, double* gap_m) {
  cv::Point2d centre(0, 0);
  double radius = 0.0;
  for (const cv::Point2d& p : footprint_W) centre += p * (1.0 / footprint_W.size());
  for (const cv::Point2d& p : footprint_W) radius = std::max(radius, std::hypot(p.x - centre.x, p.y - centre.y));
  for (size_t j = 0; j < found.detections.size(); ++j) {
    const PlanePose2d& pose = found.detections[j].pose_W;
    const double far_m = radius + outlines.reach_m + kNeighbourClearanceM;
    if (static_cast<int>(j) == d || std::hypot(pose.x_m - centre.x, pose.y_m - centre.y) > far_m) continue;
    *gap_m = FootprintGapM(footprint_W, outlines.outline_W[j]);
    if (*gap_m < kNeighbourClearanceM) return static_cast<int>(j);
  }
  return -1;
}

// Why a grasp on detection d at X_WT is refused, or kUnspecified when it is not; *message says why. The other
// parts found are checked by their posed outlines (a clearance in metres), the rest of the foreground (objects, a
// part not found) by its pixels.
PickRejectionReason NeighbourVerdict(const PlanarDetectionResult& found, int d, const Eigen::Isometry3d& X_WT,
                                     const FoundOutlines& outlines, const std::vector<cv::Point2d>& footprint_T,
                                     const cv::Matx33d& H_WI, std::string* message) {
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
  double gap_m = 0.0;
  if (const int j = NearestNeighbourHit(FootprintW(footprint_T, X_WT), found, d, outlines, &gap_m); j >= 0) {
    *message = absl::StrCat("the gripper footprint on detection ", d, " comes within ", gap_m * 1e3,
                            " mm of detection ", j, " (", kNeighbourClearanceM * 1e3, " mm needed)");
    return PickRejectionReason::kFootprintCollision;
  }
  std::vector<std::vector<cv::Point2d>> others;
  for (size_t j = 0; j < outlines.outline_W.size(); ++j) {
    if (static_cast<int>(j) != d) others.push_back(outlines.outline_W[j]);
  }
  const FootprintHit hit = FootprintForeground(footprint_T, X_WT, outlines.outline_W[d], found.foreground_roi,
                                               found.roi_px, H_WI, kOwnMarginPx, kFootprintGrowPx, others);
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
  const FoundOutlines outlines = PosedOutlines(found, outline_O);
  for (const GraspCandidate& c : candidates) {
    std::string message;
    const PickRejectionReason reason = NeighbourVerdict(found, c.instance, c.X_WT, outlines, footprint_T, H_WI, &message);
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
