#pragma once
// PlanarPartDetector: finds flat parts lying on a plane (conveyor) in a gray image and estimates each one's full
// 2D pose (0-360 deg, optionally mirrored). The seed 001 pipeline, generalised: contrast normalisation ->
// per-image threshold (Otsu, on a background-flattened image where illumination is uneven) -> ROI -> contours ->
// minAreaRect -> comparison with the part's 2D template at the rectangle-aligned candidate orientations (IoU) ->
// sub-pixel refinement of the template alignment (signed-distance Gauss-Newton). Blob geometry is evaluated in
// the robot plane W through the image -> plane homography H_WI, so perspective does not distort the comparison.
// Built once per (template, params); Detect() is const and thread-safe (no mutable state).

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/calibration/homography.h"
#include "engine/recognition2d/multi_part_search.h"
#include "engine/recognition2d/planar_detection.h"
#include "engine/recognition2d/part_template_2d.h"
#include "engine/recognition2d/template_fit_2d.h"

namespace binpick {

class PlanarPartDetector {
 public:
  // Prepares the template-derived data (IoU grid, signed distance field). InvalidArgument for bad params.
  static absl::StatusOr<PlanarPartDetector> Create(const PartTemplate2d& part_template,
                                                   const PlanarDetectionParams& params = {});

  // Detects parts in `gray` (CV_8UC1, px) whose image -> robot-plane homography is H_WI (metres). Use
  // ScaleHomography() for an uncalibrated, fronto-parallel camera. InvalidArgument for an empty, zero-size or
  // non-gray8 image, a singular/non-finite H_WI or an ROI outside the image. An image without parts is not an
  // error: the result has no detections and quality.verdict says why.
  absl::StatusOr<PlanarDetectionResult> Detect(const cv::Mat& gray, const cv::Matx33d& H_WI) const;

  const PartTemplate2d& part_template() const { return fit_.part_template(); }
  const PlanarDetectionParams& params() const { return params_; }

  // The part's outer outline in O (metres, counter-clockwise), from the template mask.
  const std::vector<cv::Point2d>& outline_O() const { return outline_O_; }

 private:
  PlanarPartDetector(TemplateFit2d fit, MultiPartSearch search, const PlanarDetectionParams& params);

  TemplateFit2d fit_;  // the template and its fit data (IoU grid, signed distance field, candidate mode)
  MultiPartSearch search_;  // several parts in one blob
  std::vector<cv::Point2d> outline_O_;
  PlanarDetectionParams params_;
};

// H_WI for a camera looking straight down at the plane: p_W = (u * m_per_px, v * m_per_px).
cv::Matx33d ScaleHomography(double m_per_px);

}  // namespace binpick
