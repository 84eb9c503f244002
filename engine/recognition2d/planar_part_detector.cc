#include "engine/recognition2d/planar_part_detector.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "engine/common/stopwatch.h"
#include "engine/recognition2d/blob_attachment_removal.h"
#include "engine/recognition2d/blob_own_threshold.h"
#include "engine/recognition2d/blob_plateau.h"
#include "engine/recognition2d/contrast_normalisation.h"
#include "engine/recognition2d/detection_verdict.h"
#include "engine/recognition2d/foreground_threshold.h"
#include "engine/recognition2d/planar_blob.h"

namespace binpick {
namespace {

// Where the blobs of one image live: the ROI (px of the full image), the image -> plane homography, the
// template's area in ROI px (at the ROI centre's scale), the foreground mask (ROI px) and the radius of the
// opening that cuts attachments off a blob (px).
struct BlobFrame {
  cv::Rect roi;
  cv::Matx33d H_WI;
  double template_area_px = 0.0;
  const cv::Mat* binary = nullptr;
  int attachment_radius_px = 0;
  const MultiPartSearch* search = nullptr;
  const cv::Mat* gray = nullptr;        // the raw ROI image
  bool part_brighter = true;
  double belt_level = 0.0;              // median raw level of the ROI (part bright) and the pixel noise sigma
  double noise_levels = 0.0;
  const ForegroundMask* mask = nullptr;  // the image's threshold (its levels, for each blob's own level)
  double half_thickness_px = 0.0;         // the part's half thickness at the ROI centre's scale
};

// How far a blob's rim may move when it is segmented at its own level, px (the threshold's blur is <= 2 px).
constexpr int kOwnLevelPadPx = 6;

// A part-like blob stands out of the belt by at least this many noise sigmas (its 75th percentile level): a blob
// of thresholded noise on an empty, low-contrast belt does not.
constexpr double kMinBlobSnr = 3.0;

// A piece at the border smaller than a speck but at least this (of the part's area) can be a part cut by the border
// (below it, lint: the eval's largest debris, a 25 x 1 mm thread, is 0.8 % of the L joint; a part's last few px),
// and reaching at least this (of the part's half thickness) deep into the image: a lamp's reflection on the belt is
// a thin streak (the eval's: 2-5 px across), a part's piece as thick as the part where the border cuts it.
constexpr double kMinBorderPieceRatio = 0.02;
constexpr double kMinBorderPieceDepthRel = 0.45;

// Outline support below which a part found among several is not looked for any further.
constexpr double kMinFoundSupport = 0.35;
// Unexplained blob area (of one part's) beside the parts found in it that counts as an unknown object.
constexpr double kUnknownLeftover = 0.15;
// A blob this much larger than one part is searched for several even when one part fits it (a part lying mostly
// on another passes the area and agreement rules alone).
constexpr double kSearchAboveAreaRatio = 1.12;

// InvalidArgument for an empty or non-gray8 image or a non-finite or singular H_WI.
absl::Status ValidateDetectInput(const cv::Mat& gray, const cv::Matx33d& H_WI) {
  if (gray.empty() || gray.cols <= 0 || gray.rows <= 0) {
    return absl::InvalidArgumentError("image is empty (0 x 0 px); send a gray8 image");
  }
  if (gray.type() != CV_8UC1) {
    return absl::InvalidArgumentError(absl::StrCat("image must be 8-bit single channel (gray8), got ",
                                                   gray.channels(), " channel(s) of depth code ", gray.depth()));
  }
  for (const double h : H_WI.val) {
    if (!std::isfinite(h)) return absl::InvalidArgumentError("image -> plane homography has NaN");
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

// The accepted fit `best` of the blob with outer contour `contour` (px of a crop at `offset` in the ROI) as a
// detection; an error when the part origin maps beyond the horizon (cannot happen for a real camera).
absl::StatusOr<PlanarDetection> MakeDetection(const TemplateHypothesis2d& best, const std::vector<cv::Point>& contour,
                                              const cv::Point& offset, double area_ratio, const BlobFrame& frame) {
  PlanarDetection det;
  det.pose_W = PlanePose2d{best.t_W.x, best.t_W.y, WrapAngle(best.yaw)};
  absl::StatusOr<ImagePose2d> pose_I = MapPlanePoseToImage(frame.H_WI, det.pose_W);
  if (!pose_I.ok()) return pose_I.status();
  det.pose_I = *pose_I;
  det.mirrored = best.mirrored;
  det.score = best.iou;
  det.area_ratio = area_ratio;
  det.fit_rms_m = best.rms_m;
  det.contour_I = contour;
  for (cv::Point& p : det.contour_I) p += frame.roi.tl() + offset;
  det.rect_I = cv::minAreaRect(det.contour_I);
  return det;
}

// A blob without a brightness plateau is glare (engine/recognition2d/blob_plateau.h): not part-like; says so in
// the rejection's message.
bool IsGlare(const std::vector<cv::Point>& contour, const cv::Point& offset, const BlobFrame& frame,
             BlobRejection* rej) {
  int p75 = 0;
  const double plateau = BlobPlateauFraction(*frame.gray, contour, offset, frame.part_brighter, &p75);
  if (p75 - frame.belt_level < kMinBlobSnr * std::max(1.0, frame.noise_levels)) {
    rej->message = absl::StrCat(rej->message, " (noise: ", p75 - frame.belt_level, " levels above the belt)");
    return true;
  }
  if (plateau >= kMinPlateauFraction) {
    rej->message = absl::StrCat(rej->message, " (plateau ", plateau, ")");
    return false;
  }
  rej->message = absl::StrCat(rej->message, " (glare: only ", plateau, " of it on a plateau)");
  return true;
}

// The centre of a found part's posed template (its O mapped back into the image), px.
cv::Point2d PartCentreI(const TemplateHypothesis2d& h, const cv::Matx33d& H_WI) {
  absl::StatusOr<ImagePose2d> pose_I = MapPlanePoseToImage(H_WI, PlanePose2d{h.t_W.x, h.t_W.y, h.yaw});
  return pose_I.ok() ? pose_I->p_I : cv::Point2d(0, 0);
}

// A blob larger than one part: the parts found in it (engine/recognition2d/multi_part_search.h) become detections
// sharing its blob id (touching, or overlapped) when their outline supports them; a part whose outline does not
// is a TOUCHING_PARTS rejection; what the parts leave unexplained, an UNKNOWN_OBJECT rejection (and the parts
// beside it are marked beside_unknown); nothing found: UNKNOWN_OBJECT. All part-like.
// With only_if_several, a blob holding one part and nothing else is left to the single-part rules (false).
bool ReportSeveralParts(const PlanarBlob& blob, const std::vector<cv::Point>& contour, const cv::Point& offset,
                        const BlobFrame& frame, const TemplateFit2d& fit, const PlanarDetectionParams& params,
                        BlobRejection rej, bool only_if_several, PlanarDetectionResult* result) {
  if (!only_if_several && IsGlare(contour, offset, frame, &rej)) {
    rej.reason = BlobRejectionReason::kAreaMismatch;
    result->rejections.push_back(rej);
    return true;
  }
  rej.part_like = true;
  const MultiPartResult found = frame.search->Search(blob, fit, params, kMinFoundSupport);
  const double part_area_m2 = fit.part_template().area_m2();
  const bool leftover = found.unexplained_area_m2 >= kUnknownLeftover * part_area_m2;
  if (only_if_several && found.parts.size() < 2 && !leftover) return false;
  const int blob_id = static_cast<int>(result->rejections.size() + result->detections.size());
  for (const FoundPart2d& p : found.parts) {
    if (p.support < params.min_outline_support && !p.overlapped) {
      BlobRejection weak = rej;
      weak.reason = BlobRejectionReason::kTouchingParts;
      weak.centre_I = PartCentreI(p.h, frame.H_WI);
      weak.message = absl::StrCat("a part lying against another: only ", p.support,
                                  " of its outline is visible (", params.min_outline_support, " needed for a pose)");
      result->rejections.push_back(weak);
      continue;
    }
    absl::StatusOr<PlanarDetection> det = MakeDetection(p.h, contour, offset, rej.area_ratio, frame);
    if (!det.ok()) continue;
    det->score = p.support;
    det->blob_id = blob_id;
    det->overlapped = p.overlapped;
    det->beside_unknown = leftover;
    det->outline_support = p.support;
    result->detections.push_back(*std::move(det));
  }
  if (!leftover) return true;
  rej.reason = BlobRejectionReason::kUnknownObject;
  rej.message = absl::StrCat(found.unexplained_area_m2 * 1e6, " mm^2 of a blob ", rej.area_ratio,
                             " times the part's area is not explained by the ", found.parts.size(),
                             " part(s) found in it: an unknown object");
  result->rejections.push_back(rej);
  return true;
}

// A blob (outer contour `contour`, px of a crop at `offset` in the ROI) smaller than a speck that touches the ROI
// border, at least kMinBorderPieceRatio of the part, kMinBorderPieceDepthRel of its half thickness deep and bright
// like a part (not glare, not noise: IsGlare) may be the piece of a part cut by the border that is in view: it is
// a part-like TOUCHES_BORDER rejection (the pick NOT_PICKABLE, not NO_PARTS) and true; false for anything else (a
// speck).
// The radius of the largest disc inside the blob (outer contour `contour`, px of a crop at `offset` in an ROI of
// roi_size) that may reach beyond the ROI's border where the blob touches it (the piece goes on out of view), px.
double BorderPieceDepthPx(const std::vector<cv::Point>& contour, const cv::Point& offset, const cv::Size& roi_size,
                          int reach_px) {
  const cv::Rect b = cv::boundingRect(contour);
  cv::Mat inside = cv::Mat::zeros(b.size(), CV_8UC1);
  cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{contour}, cv::Scalar(255), cv::LINE_8, 0, -b.tl());
  const cv::Rect in_roi = b + offset;
  const bool left = in_roi.x <= 0, top = in_roi.y <= 0, right = in_roi.br().x >= roi_size.width,
             bottom = in_roi.br().y >= roi_size.height;
  cv::Mat continued, padded;
  cv::copyMakeBorder(inside, continued, top * reach_px, bottom * reach_px, left * reach_px, right * reach_px,
                     cv::BORDER_REPLICATE);
  cv::copyMakeBorder(continued, padded, !top * reach_px + 1, !bottom * reach_px + 1, !left * reach_px + 1,
                     !right * reach_px + 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat distance;
  cv::distanceTransform(padded, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  double depth_px = 0.0;
  cv::minMaxLoc(distance(cv::Rect(reach_px + 1, reach_px + 1, b.width, b.height)), nullptr, &depth_px);
  return depth_px;
}

bool IsPartPieceAtTheBorder(const std::vector<cv::Point>& contour, const cv::Point& offset, const BlobFrame& frame,
                            PlanarDetectionResult* result) {
  const double area_px = cv::contourArea(contour);
  BlobRejection rej;
  const cv::Rect box = cv::boundingRect(contour) + offset;
  if (area_px < kMinBorderPieceRatio * frame.template_area_px || PassesBorderRule(box, frame.roi.size(), &rej)) {
    return false;
  }
  const double min_depth_px = kMinBorderPieceDepthRel * frame.half_thickness_px;
  const int reach_px = 2 * static_cast<int>(std::ceil(frame.half_thickness_px)) + 1;  // never what limits the disc
  if (BorderPieceDepthPx(contour, offset, frame.roi.size(), reach_px) < min_depth_px) return false;
  rej.area_ratio = area_px / frame.template_area_px;
  rej.centre_I = cv::Point2d(box.x + 0.5 * box.width + frame.roi.x, box.y + 0.5 * box.height + frame.roi.y);
  rej.message = absl::StrCat("a piece of ", rej.area_ratio, " of the part's area at the ROI/image border, smaller ",
                             "than a speck but bright like a part: a part cut by the border?");
  if (IsGlare(contour, offset, frame, &rej)) return false;
  rej.part_like = true;
  result->rejections.push_back(std::move(rej));
  return true;
}

// A blob smaller than a speck: a part's piece at the border (IsPartPieceAtTheBorder) or a speck (counted). True
// for both: the blob is judged.
bool JudgedAsSmall(const std::vector<cv::Point>& contour, const cv::Point& offset, const BlobFrame& frame,
                   const PlanarDetectionParams& params, PlanarDetectionResult* result) {
  if (cv::contourArea(contour) >= params.speck_area_ratio * frame.template_area_px) return false;
  if (!IsPartPieceAtTheBorder(contour, offset, frame, result)) ++result->specks;
  return true;
}

// One blob (outer contour i of `blobs`, px of a crop at `offset` in the ROI): a speck (counted), a rejection by the
// first rule it fails (part-like unless it is small), or a detection.
void JudgeBlob(const BlobContours& blobs, int i, const cv::Point& offset, const BlobFrame& frame,
               const TemplateFit2d& fit, const PlanarDetectionParams& params, PlanarDetectionResult* result) {
  const std::vector<cv::Point>& contour = blobs.contours[i];
  if (JudgedAsSmall(contour, offset, frame, params, result)) return;
  const PartTemplate2d& part = fit.part_template();
  const cv::Point2d crop_offset(frame.roi.x + offset.x, frame.roi.y + offset.y);
  BlobRejection rej;
  const cv::Rect box = cv::boundingRect(contour) + offset;
  rej.centre_I = cv::Point2d(box.x + 0.5 * box.width + frame.roi.x, box.y + 0.5 * box.height + frame.roi.y);
  const auto reject = [&](bool part_like) {
    rej.part_like = part_like && !IsGlare(contour, offset, frame, &rej);
    result->rejections.push_back(rej);
  };
  if (!PassesBorderRule(box, frame.roi.size(), &rej)) return reject(true);
  const PlanarBlob blob = BlobInPlane(blobs, i, crop_offset, frame.H_WI, 0.02 * frame.template_area_px);
  if (!PassesAreaRule(blob.area_m2, part.area_m2(), params, &rej)) {
    if (rej.area_ratio > params.max_area_ratio) {
      ReportSeveralParts(blob, contour, offset, frame, fit, params, rej, false, result);
      return;
    }
    return reject(ClassifyAreaMismatch(rej.area_ratio, params, &rej));
  }
  if (rej.area_ratio > kSearchAboveAreaRatio &&
      ReportSeveralParts(blob, contour, offset, frame, fit, params, rej, true, result)) {
    return;
  }
  const cv::RotatedRect rect_W = cv::minAreaRect(blob.rings_Wf[0]);
  if (!PassesShapeRule(rect_W, part.min_area_rect_O(), params, &rej)) return reject(true);
  const TemplateHypothesis2d best = fit.Fit(blob, rect_W, params);
  result->quality.best_agreement = std::max(result->quality.best_agreement, best.iou);
  if (!PassesAgreementRule(best.iou, params, &rej)) return reject(true);
  absl::StatusOr<PlanarDetection> detection = MakeDetection(best, contour, offset, rej.area_ratio, frame);
  if (detection.ok()) result->detections.push_back(*std::move(detection));
}

// One outer contour i of `blobs`, the contours of `binary` (a mask at `offset` in the ROI): a speck, or its
// attachments cut off (debris) and each piece left judged.
void MatchPiece(const cv::Mat& binary, const BlobContours& blobs, int i, const cv::Point& offset,
                const BlobFrame& frame, const TemplateFit2d& fit, const PlanarDetectionParams& params,
                PlanarDetectionResult* result) {
  const std::vector<cv::Point>& contour = blobs.contours[i];
  if (JudgedAsSmall(contour, offset, frame, params, result)) return;
  const int radius = frame.attachment_radius_px;
  const CleanedBlob cleaned = RemoveBlobAttachments(binary, contour, radius, AttachmentReachPx(radius));
  if (!cleaned.changed) return JudgeBlob(blobs, i, offset, frame, fit, params, result);
  result->debris_px += cleaned.removed_px;
  for (size_t j = 0; j < cleaned.contours.contours.size(); ++j) {
    if (!cleaned.contours.is_hole(j)) {
      JudgeBlob(cleaned.contours, static_cast<int>(j), offset + cleaned.offset, frame, fit, params, result);
    }
  }
}

// One outer contour of the image's mask: a speck, or segmented again at its own level
// (engine/recognition2d/blob_own_threshold.h) and each piece matched.
void MatchBlob(const BlobContours& blobs, int i, const BlobFrame& frame, const TemplateFit2d& fit,
               const PlanarDetectionParams& params, PlanarDetectionResult* result) {
  const std::vector<cv::Point>& contour = blobs.contours[i];
  if (JudgedAsSmall(contour, cv::Point(0, 0), frame, params, result)) return;
  const OwnLevelBlob own = SegmentBlobAtOwnLevel(*frame.mask, contour, kOwnLevelPadPx);
  if (!own.changed) return MatchPiece(*frame.binary, blobs, i, cv::Point(0, 0), frame, fit, params, result);
  const BlobContours pieces = FindBlobContours(own.binary);
  for (size_t j = 0; j < pieces.contours.size(); ++j) {
    if (!pieces.is_hole(j)) MatchPiece(own.binary, pieces, static_cast<int>(j), own.offset, frame, fit, params, result);
  }
}

}  // namespace

cv::Matx33d ScaleHomography(double m_per_px) {
  return cv::Matx33d(m_per_px, 0, 0, 0, m_per_px, 0, 0, 0, 1);
}

PlanarPartDetector::PlanarPartDetector(TemplateFit2d fit, MultiPartSearch search, const PlanarDetectionParams& params)
    : fit_(std::move(fit)), search_(std::move(search)), params_(params) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(fit_.part_template().mask().clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  size_t largest = 0;
  for (size_t i = 1; i < contours.size(); ++i) {
    if (contours[i].size() > contours[largest].size()) largest = i;
  }
  if (contours.empty()) return;
  for (const cv::Point& p : contours[largest]) outline_O_.push_back(fit_.part_template().MaskToO(cv::Point2d(p)));
}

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
  return PlanarPartDetector(TemplateFit2d::Build(part_template), MultiPartSearch::Build(part_template), params);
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
  const int median_level = HistogramPercentile(stats.histogram, stats.samples, 0.5);
  const double belt_level = params_.part_brighter_than_background ? median_level : 255 - median_level;
  const int attachment_radius_px =
      static_cast<int>(std::floor(params_.attachment_radius_rel * fit_.half_thickness_m() / *m_per_px));
  const BlobFrame frame{*roi, H_WI, part.area_m2() / (*m_per_px * *m_per_px), &mask.binary, attachment_radius_px,
                        &search_, &image, params_.part_brighter_than_background, belt_level, stats.noise_levels,
                        &mask, fit_.half_thickness_m() / *m_per_px};
  for (size_t i = 0; i < blobs.contours.size(); ++i) {
    if (!blobs.is_hole(i)) MatchBlob(blobs, static_cast<int>(i), frame, fit_, params_, &result);
  }
  RankAndLimitDetections(params_.max_detections, &result);
  result.foreground_roi = mask.binary;
  result.roi_px = *roi;
  q.verdict = DetectionVerdict(result);
  result.timings.match_s = SecondsSince(stage);
  result.timings.total_s = SecondsSince(start);
  return result;
}

}  // namespace binpick
