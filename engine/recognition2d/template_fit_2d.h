#pragma once
// Stage 4 of the 2D detector: the template fit. A blob in the robot plane W is compared with the part's 2D
// template at candidate poses (the 4 orientations that align the template's minimum-area rectangle with the
// blob's, x2 when the part may lie mirrored; or every dense_candidate_step_deg for a template whose rectangle
// orientation is ill-defined, e.g. round parts), each placed so the silhouette centroids coincide; the agreement
// is the IoU of the blob with the posed template, rasterised on a coarse grid (about 80 px across the part). The
// two best candidates are refined by Gauss-Newton on the signed distance of the blob boundary to the template
// boundary (Huber weights), and the better refined pose is kept.
// Built once per template (TemplateFit2d::Build); const methods are thread-safe; deterministic.

#include <vector>

#include <opencv2/core.hpp>

#include "engine/recognition2d/part_template_2d.h"
#include "engine/recognition2d/planar_blob.h"
#include "engine/recognition2d/planar_detection.h"

namespace binpick {

// A posed template hypothesis: p_W = t_W + R(yaw) * M * p_O with M = diag(1, mirrored ? -1 : 1).
struct TemplateHypothesis2d {
  cv::Point2d t_W;       // O in W, metres
  double yaw = 0.0;      // of +X_O in W, radians
  bool mirrored = false;
  double iou = 0.0;      // agreement with the blob, 0..1
  double rms_m = 0.0;    // RMS distance of the blob boundary to the template boundary (after Refine)
};

class TemplateFit2d {
 public:
  // Prepares the IoU grid, the signed distance field and the candidate mode of `part_template` (non-empty).
  static TemplateFit2d Build(const PartTemplate2d& part_template);

  // The best refined hypothesis for `blob`, whose minimum-area rectangle in W is rect_W. Uses the params'
  // allow_mirrored, dense_candidate_step_deg and refine_iterations. iou = -1 when there is no candidate.
  TemplateHypothesis2d Fit(const PlanarBlob& blob, const cv::RotatedRect& rect_W,
                           const PlanarDetectionParams& params) const;

  // The unrefined candidates (iou set), in generation order: per face (plain, then mirrored), per orientation.
  std::vector<TemplateHypothesis2d> Candidates(const PlanarBlob& blob, const cv::RotatedRect& rect_W,
                                               const PlanarDetectionParams& params) const;

  // IoU of the blob (its rings in W, its area in m^2) with the template posed by h.
  double Iou(const PlanarBlob& blob, const TemplateHypothesis2d& h) const;

  // h after up to `iterations` Gauss-Newton steps on the boundary points pts_W, with its rms_m.
  TemplateHypothesis2d Refine(const std::vector<cv::Point2d>& pts_W, TemplateHypothesis2d h, int iterations) const;

  // Signed distance (metres, negative inside) of p_W to the boundary of the template posed by h.
  double SignedDistanceM(const TemplateHypothesis2d& h, const cv::Point2d& p_W) const;

  // True when the template's rectangle orientation is ill-defined (its area rises by < 3 % within 10 deg of the
  // minimum): dense candidates are used.
  bool dense_candidates() const { return dense_candidates_; }
  // Half the part's thickness: the largest distance of a silhouette point to its boundary, metres.
  double half_thickness_m() const { return half_thickness_m_; }
  // The template the fit was built from (a copy, owned).
  const PartTemplate2d& part_template() const { return template_; }

 private:
  TemplateFit2d() = default;

  PartTemplate2d template_;
  cv::Mat iou_mask_;        // template at iou_m_per_px_, CV_8UC1
  double iou_m_per_px_ = 0.0;
  cv::Point2d iou_p_O_;     // O in the IoU grid, px
  int iou_area_px_ = 0;
  cv::Mat sdf_;             // signed distance to the template boundary, CV_32F, template px, negative inside
  bool dense_candidates_ = false;
  cv::Point2d centroid_T_;  // silhouette centroid in O, metres
  double half_thickness_m_ = 0.0;
};

}  // namespace binpick
