#pragma once
// PickResult: what one PlanPicks answers, in engine types: the verdict, the part instances found, the ranked
// grasps and everything that was not offered with the reason. Poses are in the result frame W: the world of the
// cell, or the sensor frame S for a 3D pick without a cell (then W = S, see PickResult::frame). SI units.
// Plain data; no invariants beyond the field comments.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "engine/calibration/homography.h"
#include "engine/recognition2d/planar_part_detector.h"

namespace binpick {

// Overall verdict of a pick.
enum class PickStatus {
  kUnspecified = 0,
  kGraspsFound = 1,   // at least one grasp is offered
  kNoParts = 2,       // usable data, no part in it (bin or belt empty)
  kNotPickable = 3,   // parts (or unrecognized surface) seen, no grasp offered: see the rejections
  kPoorImage = 4,     // 2D: too dark or too little contrast to tell
};
// The API's spelling ("PICK_STATUS_GRASPS_FOUND", ...), as printed in debug captions.
const char* PickStatusName(PickStatus status);

// Why something (a blob, a grasp, a detection, the whole scene) was not offered.
enum class PickRejectionReason {
  kUnspecified = 0,
  kTouchesBorder = 1,         // 2D: blob cut by the ROI or image border
  kAreaMismatch = 2,          // 2D: blob area does not fit the part
  kShapeMismatch = 3,         // 2D: blob rectangle does not fit the part
  kLowAgreement = 4,          // 2D: blob outline does not fit the template
  kOverLimit = 5,             // beyond max_detections (2D blob) or not planned (3D, deadline or limit)
  kNoGraspPoints = 6,         // the part defines no grasp points
  kCloudCollision = 7,        // 3D: the gripper would enter occupied or unknown space
  kBinCollision = 8,          // 3D: the gripper would hit the bin
  kApproachPath = 9,          // 3D: blocked on the way in
  kRetreatPath = 10,          // 3D: blocked on the way out with the held part
  kTilt = 11,                 // the approach tilts more than the cell allows
  kLowConfidence = 12,        // 3D: the recognition is not sure enough of the instance
  kRecentlyFailed = 13,       // 2D: the cell reported a failure of the same grasp here a moment ago
  kNoGripper = 14,            // 3D: no gripper, so no grasp can be collision-checked
  kNoSeal = 15,               // 3D vacuum: the surface under the cup's lip is not one flat face of the part
  kUnrecognizedSurface = 16,  // 3D: surface in the bin that no detection explains
  kBudgetExhausted = 17,      // 3D: the search's time budget ran out before it had looked at the whole scene
  kTouchingParts = 18,        // 2D: parts lying against each other whose outline does not support a pose
  kOverlappingParts = 19,     // 2D: a part lying on or under another: reported, never offered
  kUnknownObject = 20,        // 2D: part-sized foreground that is not the part
  kFootprintCollision = 21,   // 2D: the gripper's footprint on the belt would hit a neighbouring part or object
};

// One part instance found.
struct PickDetection {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // the part frame O in the result frame
  double score = 0.0;         // 0..1, higher is better (2D: IoU of blob and posed template; 3D: detector score)
  double fit_rms_m = 0.0;     // 2D: outline fit; 3D: ICP residual
  // 2D only: O and the direction of +X_O in the image, the yaw of +X_O about world Z, lying on its other face.
  std::optional<ImagePose2d> pose_I;
  double yaw_rad = 0.0;
  bool mirrored = false;
  // 3D only: the acceptance test's figures (PartDetector's Detection).
  double inlier_fraction = 0.0;
  double visible_fraction = 0.0;
  double p_value = 0.0;
  // 3D only: turned poses of the part (result frame) the view cannot tell from X_WO because it shows the same
  // surface at them (Detection::turn_alternatives_X_SO); grasps on it are the ones that are the same at each.
  std::vector<Eigen::Isometry3d> turn_alternatives_X_WO;
};

// A grasp the robot can execute: where the TCP goes.
struct PickGrasp {
  int detection_id = 0;       // index into PickResult::detections
  std::string grasp_point;    // name of the part's grasp point taken
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  // TCP in the result frame
  double score = 0.0;         // ranking score, higher is better
  double wrist_yaw_rad = 0.0; // about the approach axis from the reference TCP orientation
  double tilt_rad = 0.0;      // approach (+Z_T) from the vertical
  double clearance_m = 0.0;   // 3D: to the nearest obstacle along the rays (+infinity: clear); 2D: 0
  // Detections whose removal leaves this grasp valid (several picks per scan).
  std::vector<int> independent_of_detections;
};

// Something not offered, with its reason and a message saying what was wrong.
struct PickRejection {
  PickRejectionReason reason = PickRejectionReason::kUnspecified;
  std::string message;
  int detection_id = -1;                      // -1: not a reported detection (a blob, the whole scene)
  std::string grasp_point;                    // grasp rejections: the grasp point
  std::optional<Eigen::Isometry3d> X_WT;      // grasp rejections: the TCP pose refused
  std::optional<cv::Point2d> centre_I;        // 2D blob rejections: the blob's centre, px
};

// Frame the result's poses are in.
enum class PickFrame { kWorld, kSensor };

struct PickResult {
  PickStatus status = PickStatus::kUnspecified;
  PickFrame frame = PickFrame::kWorld;        // kSensor: a 3D pick without a cell (W = S throughout)
  std::vector<PickDetection> detections;      // best first
  std::vector<PickGrasp> grasps;              // rank order, best first
  std::vector<PickRejection> rejections;
  std::optional<ImageQuality> image_quality;  // 2D: the image's figures and verdict
  std::optional<int64_t> unexplained_points;  // 3D: searched scene points no detection explains
  // 3D: the detector's time budget ran out before the search was done (fewer parts than asked for may be there
  // than were found). Then the status is never kNoParts: with no detection it is kNotPickable with a
  // kBudgetExhausted rejection, so a cell loop retries instead of taking a timeout for an empty bin.
  bool budget_exhausted = false;
  std::string budget_exhausted_stage;         // the stage it cut ("detect.search", ...); empty unless exhausted
  // 3D without a cell bin: support planes (floor, table) estimated from the scene and left out of the search as a
  // bin floor is (engine/cloud/support_planes.h); 0 = none (a cell bin was known, or no plane large enough).
  int estimated_support_planes = 0;
  std::string debug_png;                      // PickOptions::debug_png: the annotated picture
};

}  // namespace binpick
