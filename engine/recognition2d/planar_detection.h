#pragma once
// The parameters and results of the 2D detector (PlanarPartDetector) and of its stages: image statistics and
// contrast normalisation, the foreground threshold, blobs, the template fit and the verdicts. Plain value types;
// copyable; no thread-safety concerns.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "engine/calibration/homography.h"

namespace binpick {

struct PlanarDetectionParams {
  cv::Rect roi_px;                     // region of interest, px; empty = whole image
  bool part_brighter_than_background = true;
  bool allow_mirrored = false;         // the part may lie on either face (template mirrored about X_O)
  int max_detections = 8;
  double min_contrast_levels = 12.0;   // p99 - p1 gray levels below this: image too dark / flat, no detection
  double uneven_illumination = 0.12;   // background range / contrast above this -> flatten before Otsu
  double blur_sigma_px = 1.0;          // Gaussian pre-smoothing, px (0 = none)
  double min_area_ratio = 0.80;        // blob area / template area accepted range
  double max_area_ratio = 1.25;
  double max_rect_side_error = 0.20;   // relative difference of rectangle sides (sorted) to the template's
  double min_iou = 0.80;               // blob/template agreement for an accepted detection
  double speck_area_ratio = 0.15;      // blobs smaller than this (of the template) are noise, not reported
  double part_like_area_ratio = 0.4;   // a blob too small for the part but at least this (of the template) is a
                                       // part-sized unknown object (NOT_PICKABLE), smaller ones glare or debris
  double attachment_radius_rel = 0.3;  // opening radius that cuts debris off a blob, of the part's half thickness
  double min_outline_support = 0.6;    // a part among several in one blob is reported with its pose when at least
                                       // this fraction of its outline is confirmed by the blob's edges
  int refine_iterations = 12;          // Gauss-Newton steps of the alignment refinement
  double dense_candidate_step_deg = 15.0;  // used instead of 4 rectangle candidates when the template's
                                           // rectangle orientation is ill-defined (round parts)
};

// Why a blob was not taken as a part.
enum class BlobRejectionReason {
  kUnspecified = 0,
  kTouchesBorder = 1,   // cut by the ROI / image border: pose cannot be trusted
  kAreaMismatch = 2,    // area outside [min_area_ratio, max_area_ratio] of the template
  kShapeMismatch = 3,   // rectangle sides do not fit the template's
  kLowAgreement = 4,    // best IoU with the template below min_iou
  kOverLimit = 5,       // a good blob beyond max_detections
  kTouchingParts = 6,   // several parts lying against each other, one blob: a part whose visible outline does not
                        // support its pose (the pose-supported ones are detections)
  kOverlappingParts = 7,  // parts lying on top of each other: reported, never offered
  kUnknownObject = 8,   // part-sized foreground that is not the part (or what is left of a blob beyond its parts)
};
const char* BlobRejectionReasonName(BlobRejectionReason reason);

struct BlobRejection {
  BlobRejectionReason reason = BlobRejectionReason::kUnspecified;
  std::string message;        // human-readable, with the measured and expected values
  cv::Point2d centre_I;       // blob rectangle centre, px
  double area_ratio = 0.0;    // blob area / template area
  double iou = 0.0;           // best agreement reached (0 if not evaluated)
  // Something part-like is there (a cut part, touching or overlapping parts, a part-sized unknown object), so the
  // belt is not empty: the pick is NOT_PICKABLE rather than NO_PARTS. False for glare and small debris.
  bool part_like = false;
};

// Overall verdict on the image, so a client can tell "too dark" from "no part".
enum class ImageVerdict {
  kUnspecified = 0,
  kPartsFound = 1,
  kTooDark = 2,        // low contrast and a dark mean level
  kLowContrast = 3,    // low contrast at a normal level (fog, glare, empty uniform belt)
  kNoPart = 4,         // usable image, no blob fits the template
  kForegroundNotParts = 5,  // usable image, no part found, but part-like foreground (see BlobRejection::part_like)
};
const char* ImageVerdictName(ImageVerdict verdict);

struct ImageQuality {
  double mean_level = 0.0;          // mean gray level in the ROI, 0..255
  double contrast_levels = 0.0;     // p99 - p1 gray levels in the ROI
  double noise_levels = 0.0;        // robust pixel-noise sigma estimate, gray levels
  double illumination_unevenness = 0.0;  // range of the coarse background / contrast (0 = flat)
  bool background_flattened = false;     // the adaptive (flattened) threshold was used
  double threshold_level = 0.0;     // threshold used on the normalised (and flattened) image, 0..255
  bool noise_aware_threshold = false;  // midpoint of belt and part levels (true) or plain Otsu (false)
  double foreground_fraction = 0.0; // fraction of ROI pixels above the threshold
  double best_agreement = 0.0;      // highest blob/template IoU seen (0 if no blob evaluated)
  ImageVerdict verdict = ImageVerdict::kUnspecified;
};

struct StageTimings {                // seconds
  double normalise_s = 0.0;          // ROI crop, histogram, contrast stretch
  double threshold_s = 0.0;          // smoothing, illumination check / flattening, Otsu
  double contours_s = 0.0;           // contour extraction
  double match_s = 0.0;              // per-blob checks, template comparison, refinement
  double total_s = 0.0;
};

struct PlanarDetection {
  ImagePose2d pose_I;        // the part origin O in the image (sub-pixel, from the template alignment) and the
                             // direction of O's +X axis in the image (angle from +u towards +v, radians)
  PlanePose2d pose_W;        // X_WO in the robot plane: O's position (metres) and yaw of +X_O (radians)
  bool mirrored = false;     // lying on its other face: p_W = p_WO + R(yaw) * diag(1, -1) * p_O
  double score = 0.0;        // IoU of the blob with the posed template, 0..1
  double area_ratio = 0.0;   // blob area / template area
  double fit_rms_m = 0.0;    // RMS distance of the blob boundary to the posed template boundary, metres
  // The blob it was found in (an index per image): detections sharing it lie against each other (touching) or on
  // top of each other (overlapped: reported, never offered). beside_unknown: the blob holds more than its parts
  // (an unexplained object against it). outline_support: of a part found among several, the fraction of its
  // boundary the blob's edges confirm (1 for a part alone in its blob).
  int blob_id = -1;
  bool overlapped = false;
  bool beside_unknown = false;
  double outline_support = 1.0;
  cv::RotatedRect rect_I;    // the seed's minAreaRect of the blob, px / degrees (OpenCV convention)
  std::vector<cv::Point> contour_I;  // blob outer contour, px (for debug drawing)
};

struct PlanarDetectionResult {
  std::vector<PlanarDetection> detections;  // best score first
  std::vector<BlobRejection> rejections;
  ImageQuality quality;
  StageTimings timings;
  int specks = 0;                           // blobs too small to report
  int debris_px = 0;                        // pixels cut off blobs as attachments (debris)
  cv::Mat foreground_roi;                   // the foreground mask (ROI px, 255 = foreground; shares the detector's
  cv::Rect roi_px;                          // buffer) and its ROI in the image: the gripper footprint check
};

}  // namespace binpick
