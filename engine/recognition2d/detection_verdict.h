#pragma once
// Stage 5 of the 2D detector: the verdicts. On the image: too dark or too flat to look at (before any
// thresholding), no part, parts found. On each blob, in the order the detector applies them: it must not touch
// the ROI border, its area and its rectangle sides must match the template's, and its agreement (IoU) with the
// fitted template must reach min_iou; the good blobs beyond max_detections are rejected as over the limit.
// Each rule that fails fills a BlobRejection's reason and message (with the measured and expected values).
// Free functions; thread-safe; deterministic.

#include <optional>

#include <opencv2/core.hpp>

#include "engine/recognition2d/planar_detection.h"

namespace binpick {

// kTooDark (dark mean level) or kLowContrast when the contrast is below min_contrast_levels; nullopt when the
// image is good enough to threshold. Uses quality.contrast_levels and quality.mean_level.
std::optional<ImageVerdict> LowContrastVerdict(const ImageQuality& quality, double min_contrast_levels);

// False (kTouchesBorder) when the blob's bounding box (ROI px) touches the border of an ROI of roi_size.
bool PassesBorderRule(const cv::Rect& box_roi, const cv::Size& roi_size, BlobRejection* rejection);

// Sets rejection->area_ratio = area_m2 / template_area_m2; false (kAreaMismatch) outside
// [min_area_ratio, max_area_ratio].
bool PassesAreaRule(double area_m2, double template_area_m2, const PlanarDetectionParams& params,
                    BlobRejection* rejection);

// False (kShapeMismatch) when a side of the blob's rectangle rect_W (metres) differs from the template's (rect_O,
// sides sorted) by more than max_rect_side_error of it.
bool PassesShapeRule(const cv::RotatedRect& rect_W, const cv::RotatedRect& rect_O, const PlanarDetectionParams& params,
                     BlobRejection* rejection);

// Sets rejection->iou; false (kLowAgreement) below min_iou.
bool PassesAgreementRule(double iou, const PlanarDetectionParams& params, BlobRejection* rejection);

// Sorts the detections best score first and moves those beyond max_detections to the rejections (kOverLimit).
void RankAndLimitDetections(int max_detections, PlanarDetectionResult* result);

// A blob outside the accepted area range: above it, several parts or a larger object (part-like, kUnknownObject
// until the blob is searched for several parts); below it, a part-sized unknown object (part-like, kUnknownObject)
// from part_like_area_ratio up, else glare or debris (kAreaMismatch, not part-like). Returns part_like; sets
// rejection->reason (and keeps the area message).
bool ClassifyAreaMismatch(double area_ratio, const PlanarDetectionParams& params, BlobRejection* rejection);

// kPartsFound when there is a detection, kForegroundNotParts when a rejected blob is part-like, kNoPart otherwise.
ImageVerdict DetectionVerdict(const PlanarDetectionResult& result);

}  // namespace binpick
