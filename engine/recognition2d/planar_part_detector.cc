#include "engine/recognition2d/planar_part_detector.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "engine/common/stopwatch.h"
#include "engine/recognition2d/contrast_normalisation.h"
#include "engine/recognition2d/detection_verdict.h"
#include "engine/recognition2d/foreground_threshold.h"
#include "engine/recognition2d/planar_blob.h"

namespace binpick {
namespace {

// Where the blobs of one image live: the ROI (px of the full image), the image -> plane homography and the
// template's area in ROI px (at the ROI centre's scale).
struct BlobFrame {
  cv::Rect roi;
  cv::Matx33d H_WI;
  double template_area_px = 0.0;
};

// InvalidArgument for an empty or non-gray8 image or a non-finite or singular H_WI.
absl::Status ValidateDetectInput(const cv::Mat& gray, const cv::Matx33d& H_WI) {
  if (gray.empty() || gray.cols <= 0 || gray.rows <= 0) {
    return absl::InvalidArgumentError("image is empty (0 x 0 px); send a gray8 image");
  }
  if (gray.type() != CV_8UC1) {
    return absl::InvalidArgumentError(absl::StrCat("image must be 8-bit single channel (gray8), got ",
                                                   gray.channels(), " channel(s) of depth code ", gray.depth()));
  }
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(H_WI.val[i])) return absl::InvalidArgumentError("image -> plane homography has NaN");
  }
  if (std::abs(cv::determinant(H_WI)) < 1e-300) {
    return absl::InvalidArgumentError("image -> plane homography is singular");
  }
  return absl::OkStatus();
}

// The ROI clipped to the image (the whole image for an empty ROI); InvalidArgument below 8 x 8 px.
absl::StatusOr<cv::Rect> DetectionRoi(const cv::Rect& roi_px, const cv::Size& image_size) {
  const cv::Rect image(0, 0, image_size.width, image_size.height);
  const cv::Rect roi = roi_px.area() > 0 ? (roi_px & image) : image;
  if (roi.width < 8 || roi.height < 8) {
    return absl::InvalidArgumentError("ROI lies outside the image or is smaller than 8 x 8 px");
  }
  return roi;
}

// The accepted fit `best` of the blob with outer contour `contour` (ROI px) as a detection; an error when the
// part origin maps beyond the horizon (cannot happen for a real camera).
absl::StatusOr<PlanarDetection> MakeDetection(const TemplateHypothesis2d& best, const std::vector<cv::Point>& contour,
                                              double area_ratio, const BlobFrame& frame) {
  PlanarDetection det;
  det.pose_W = PlanePose2d{best.t_W.x, best.t_W.y, WrapAngle(best.yaw)};
  absl::StatusOr<ImagePose2d> pose_I = MapPlanePoseToImage(frame.H_WI, det.pose_W);
  if (!pose_I.ok()) return pose_I.status();
  det.pose_I = *pose_I;
  det.mirrored = best.mirrored;
  det.score = best.iou;
  det.area_ratio = area_ratio;
  det.fit_rms_m = best.rms_m;
  det.rect_I = cv::minAreaRect(contour);
  det.rect_I.center += cv::Point2f(static_cast<float>(frame.roi.x), static_cast<float>(frame.roi.y));
  det.contour_I = contour;
  for (cv::Point& p : det.contour_I) p += frame.roi.tl();
  return det;
}

// One outer contour: a speck (counted), a rejection by the first rule it fails, or a detection.
void MatchBlob(const BlobContours& blobs, int i, const BlobFrame& frame, const TemplateFit2d& fit,
               const PlanarDetectionParams& params, PlanarDetectionResult* result) {
  const std::vector<cv::Point>& contour = blobs.contours[i];
  if (cv::contourArea(contour) < params.speck_area_ratio * frame.template_area_px) {
    ++result->specks;
    return;
  }
  const PartTemplate2d& part = fit.part_template();
  const cv::Point2d roi_offset(frame.roi.x, frame.roi.y);
  BlobRejection rej;
  const cv::Rect box = cv::boundingRect(contour);
  rej.centre_I = cv::Point2d(box.x + 0.5 * box.width, box.y + 0.5 * box.height) + roi_offset;
  const auto reject = [&] { result->rejections.push_back(rej); };
  if (!PassesBorderRule(box, frame.roi.size(), &rej)) return reject();
  const PlanarBlob blob = BlobInPlane(blobs, i, roi_offset, frame.H_WI, 0.02 * frame.template_area_px);
  if (!PassesAreaRule(blob.area_m2, part.area_m2(), params, &rej)) return reject();
  const cv::RotatedRect rect_W = cv::minAreaRect(blob.rings_Wf[0]);
  if (!PassesShapeRule(rect_W, part.min_area_rect_O(), params, &rej)) return reject();
  const TemplateHypothesis2d best = fit.Fit(blob, rect_W, params);
  result->quality.best_agreement = std::max(result->quality.best_agreement, best.iou);
  if (!PassesAgreementRule(best.iou, params, &rej)) return reject();
  absl::StatusOr<PlanarDetection> detection = MakeDetection(best, contour, rej.area_ratio, frame);
  if (detection.ok()) result->detections.push_back(*std::move(detection));
}

}  // namespace

cv::Matx33d ScaleHomography(double m_per_px) {
  return cv::Matx33d(m_per_px, 0, 0, 0, m_per_px, 0, 0, 0, 1);
}

PlanarPartDetector::PlanarPartDetector(TemplateFit2d fit, const PlanarDetectionParams& params)
    : fit_(std::move(fit)), params_(params) {}

absl::StatusOr<PlanarPartDetector> PlanarPartDetector::Create(const PartTemplate2d& part_template,
                                                              const PlanarDetectionParams& params) {
  if (part_template.mask().empty()) return absl::InvalidArgumentError("part template is empty");
  if (!(params.min_area_ratio > 0 && params.min_area_ratio < 1 && params.max_area_ratio > 1) ||
      !(params.min_iou > 0 && params.min_iou <= 1) || params.max_detections < 1 ||
      params.refine_iterations < 0 || !(params.dense_candidate_step_deg > 0) || params.blur_sigma_px < 0) {
    return absl::InvalidArgumentError(
        "detection params out of range: need 0 < min_area_ratio < 1 < max_area_ratio, 0 < min_iou <= 1, "
        "max_detections >= 1, refine_iterations >= 0, dense_candidate_step_deg > 0, blur_sigma_px >= 0");
  }
  return PlanarPartDetector(TemplateFit2d::Build(part_template), params);
}

// The stages in order: normalise (statistics, contrast verdict, stretch), threshold, contours, per blob the rules
// and the template fit, then rank, limit and the image verdict. Each stage's time goes to result.timings.
absl::StatusOr<PlanarDetectionResult> PlanarPartDetector::Detect(const cv::Mat& gray,
                                                                 const cv::Matx33d& H_WI) const {
  StageClock::time_point stage = StageClock::now();
  const StageClock::time_point start = stage;
  if (absl::Status s = ValidateDetectInput(gray, H_WI); !s.ok()) return s;
  absl::StatusOr<cv::Rect> roi = DetectionRoi(params_.roi_px, gray.size());
  if (!roi.ok()) return roi.status();
  PlanarDetectionResult result;
  ImageQuality& q = result.quality;
  const cv::Mat image = gray(*roi);

  const GrayStatistics stats = MeasureGrayStatistics(image);
  q.mean_level = stats.mean_level;
  q.contrast_levels = stats.contrast_levels;
  q.noise_levels = stats.noise_levels;
  if (std::optional<ImageVerdict> verdict = LowContrastVerdict(q, params_.min_contrast_levels)) {
    q.verdict = *verdict;
    result.timings.normalise_s = result.timings.total_s = SecondsSince(start);
    return result;
  }
  const cv::Mat normalised = NormaliseContrast(image, stats, params_.part_brighter_than_background);
  result.timings.normalise_s = SecondsSince(stage);

  stage = StageClock::now();
  const cv::Point2d c_I(roi->x + 0.5 * roi->width, roi->y + 0.5 * roi->height);
  absl::StatusOr<double> m_per_px = LocalMetresPerPixel(H_WI, c_I);
  if (!m_per_px.ok()) {
    return absl::InvalidArgumentError("the ROI centre maps to infinity through the image -> plane homography");
  }
  const PartTemplate2d& part = fit_.part_template();
  const cv::Size2f rect_size = part.min_area_rect_O().size;
  const PartImageScale scale{*m_per_px, part.area_m2(), std::hypot(rect_size.width, rect_size.height) / *m_per_px};
  const ForegroundMask mask =
      ThresholdForeground(normalised, stats, scale, {params_.blur_sigma_px, params_.uneven_illumination});
  q.illumination_unevenness = mask.illumination_unevenness;
  q.background_flattened = mask.background_flattened;
  q.threshold_level = mask.threshold_level;
  q.noise_aware_threshold = mask.noise_aware_threshold;
  q.foreground_fraction = mask.foreground_fraction;
  result.timings.threshold_s = SecondsSince(stage);

  stage = StageClock::now();
  const BlobContours blobs = FindBlobContours(mask.binary);
  result.timings.contours_s = SecondsSince(stage);

  stage = StageClock::now();
  const BlobFrame frame{*roi, H_WI, part.area_m2() / (*m_per_px * *m_per_px)};
  for (size_t i = 0; i < blobs.contours.size(); ++i) {
    if (!blobs.is_hole(i)) MatchBlob(blobs, static_cast<int>(i), frame, fit_, params_, &result);
  }
  RankAndLimitDetections(params_.max_detections, &result);
  q.verdict = DetectionVerdict(result);
  result.timings.match_s = SecondsSince(stage);
  result.timings.total_s = SecondsSince(start);
  return result;
}

}  // namespace binpick
