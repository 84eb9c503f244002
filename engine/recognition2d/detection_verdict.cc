#include "engine/recognition2d/detection_verdict.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace binpick {

std::optional<ImageVerdict> LowContrastVerdict(const ImageQuality& quality, double min_contrast_levels) {
  if (!(quality.contrast_levels < min_contrast_levels)) return std::nullopt;
  return quality.mean_level < 40.0 ? ImageVerdict::kTooDark : ImageVerdict::kLowContrast;
}

bool PassesBorderRule(const cv::Rect& box, const cv::Size& roi_size, BlobRejection* rejection) {
  if (box.x > 0 && box.y > 0 && box.x + box.width < roi_size.width && box.y + box.height < roi_size.height) {
    return true;
  }
  rejection->reason = BlobRejectionReason::kTouchesBorder;
  rejection->message = "blob touches the ROI/image border; its pose cannot be trusted";
  return false;
}

bool PassesAreaRule(double area_m2, double template_area_m2, const PlanarDetectionParams& params,
                    BlobRejection* rejection) {
  rejection->area_ratio = area_m2 / template_area_m2;
  if (!(rejection->area_ratio < params.min_area_ratio || rejection->area_ratio > params.max_area_ratio)) return true;
  rejection->reason = BlobRejectionReason::kAreaMismatch;
  rejection->message = absl::StrCat("blob area ", area_m2 * 1e6, " mm^2 vs template ", template_area_m2 * 1e6,
                                    " mm^2 (ratio ", rejection->area_ratio, ", accepted ", params.min_area_ratio,
                                    "..", params.max_area_ratio, ")");
  return false;
}

bool PassesShapeRule(const cv::RotatedRect& rect_W, const cv::RotatedRect& rect_O, const PlanarDetectionParams& params,
                     BlobRejection* rejection) {
  const double t_side_lo = std::min(rect_O.size.width, rect_O.size.height);
  const double t_side_hi = std::max(rect_O.size.width, rect_O.size.height);
  const double b_lo = std::min(rect_W.size.width, rect_W.size.height);
  const double b_hi = std::max(rect_W.size.width, rect_W.size.height);
  if (!(std::abs(b_lo - t_side_lo) > params.max_rect_side_error * t_side_lo ||
        std::abs(b_hi - t_side_hi) > params.max_rect_side_error * t_side_hi)) {
    return true;
  }
  rejection->reason = BlobRejectionReason::kShapeMismatch;
  rejection->message = absl::StrCat("blob rectangle ", b_hi * 1e3, " x ", b_lo * 1e3, " mm vs template ",
                                    t_side_hi * 1e3, " x ", t_side_lo * 1e3, " mm");
  return false;
}

bool PassesAgreementRule(double iou, const PlanarDetectionParams& params, BlobRejection* rejection) {
  rejection->iou = iou;
  if (!(iou < params.min_iou)) return true;
  rejection->reason = BlobRejectionReason::kLowAgreement;
  rejection->message = absl::StrCat("blob/template agreement IoU ", iou, " below ", params.min_iou);
  return false;
}

void RankAndLimitDetections(int max_detections, PlanarDetectionResult* result) {
  std::vector<PlanarDetection>& detections = result->detections;
  std::sort(detections.begin(), detections.end(),
            [](const PlanarDetection& a, const PlanarDetection& b) { return a.score > b.score; });
  while (static_cast<int>(detections.size()) > max_detections) {
    BlobRejection rej;
    rej.reason = BlobRejectionReason::kOverLimit;
    rej.message = absl::StrCat("more than max_detections = ", max_detections, " parts");
    rej.centre_I = detections.back().pose_I.p_I;
    rej.iou = detections.back().score;
    rej.area_ratio = detections.back().area_ratio;
    result->rejections.push_back(rej);
    detections.pop_back();
  }
}

bool ClassifyAreaMismatch(double area_ratio, const PlanarDetectionParams& params, BlobRejection* rejection) {
  const bool part_like = area_ratio > params.max_area_ratio || area_ratio >= params.part_like_area_ratio;
  if (!part_like) return false;
  rejection->reason = BlobRejectionReason::kUnknownObject;
  rejection->message = absl::StrCat(area_ratio > params.max_area_ratio ? "larger than one part: " : "part-sized object that is not the part: ",
                                    rejection->message);
  return true;
}

ImageVerdict DetectionVerdict(const PlanarDetectionResult& result) {
  if (!result.detections.empty()) return ImageVerdict::kPartsFound;
  for (const BlobRejection& r : result.rejections) {
    if (r.part_like) return ImageVerdict::kForegroundNotParts;
  }
  return ImageVerdict::kNoPart;
}

}  // namespace binpick
