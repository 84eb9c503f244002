#pragma once
// Several parts in one blob (issue 17): parts lying against each other, or one partly on another, form one blob
// that fits no single part. The blob (in the robot plane W) is searched for the part again and again, greedily:
//  1. the blob is rasterised on a grid of about 1/100 of the part's diameter, with its inside distance (to the
//     background) and the distance of every cell to the blob's edge;
//  2. candidate poses put the template's deepest interior point (its half thickness from the boundary) on grid
//     cells at least that deep inside the blob (every 2nd cell), at every 5 deg (and mirrored when allowed); a
//     candidate must lie inside the blob (a quick screen of 24 interior samples first, then >= 93 % of all of
//     them) and cover >= 50 % not yet explained by
//     the parts found before; the one whose boundary the blob's edges confirm best (outline support: the fraction
//     of its boundary samples within 1.5 mm of a blob edge) wins;
//  3. it is refined by the template fit's Gauss-Newton on the blob's boundary points within 4 mm, then 2 mm, of
//     its boundary (select, refine; twice), so the neighbour's outline does not pull it;
//  4. it is accepted when it still lies inside the blob and its outline support reaches min_support; its cells
//     (its outline filled, holes included) become explained, and the search goes on while at least 30 % of a part's
//     area is unexplained (4 parts at most);
//  5. with several parts found, each is refined once more on the boundary points within 2 mm of its outline that
//     are not within 1.5 mm of another part's (their contact: the blob's edge there follows neither outline, and
//     the first refinement of the first part found also saw the neighbour's points).
// Found parts whose posed silhouettes share more than 0.6 % of a part's area (18 mm^2 of the L) lie on top of each
// other (overlapping). What the parts leave unexplained is reported as an area. Built once per template; const methods
// thread-safe; deterministic (fixed grid and order, no clock).

#include <vector>

#include <opencv2/core.hpp>

#include "engine/recognition2d/part_template_2d.h"
#include "engine/recognition2d/planar_blob.h"
#include "engine/recognition2d/planar_detection.h"
#include "engine/recognition2d/template_fit_2d.h"

namespace binpick {

// One part found in a blob.
struct FoundPart2d {
  TemplateHypothesis2d h;   // pose in W (iou unset: -1)
  double inside = 0.0;      // fraction of its interior samples inside the blob
  double support = 0.0;     // fraction of its boundary samples the blob's edges confirm
  bool overlapped = false;  // shares area with another found part
};

struct MultiPartResult {
  std::vector<FoundPart2d> parts;    // in the order found
  double unexplained_area_m2 = 0.0;  // blob area no found part covers
};

class MultiPartSearch {
 public:
  // Samples the template (about 150 interior and 120 boundary points) and finds its deepest interior point.
  static MultiPartSearch Build(const PartTemplate2d& part_template);

  // Searches `blob` for several parts as described above. min_support: outline support a part needs (0..1).
  MultiPartResult Search(const PlanarBlob& blob, const TemplateFit2d& fit, const PlanarDetectionParams& params,
                         double min_support) const;

 private:
  struct Grid;
  struct Posed;  // a hypothesis with its rotation evaluated
  FoundPart2d BestCandidate(const Grid& grid, const PlanarDetectionParams& params) const;
  double Inside(const Grid& grid, const Posed& to_W, bool need_new, double* new_fraction) const;
  double Support(const Grid& grid, const Posed& to_W) const;
  void MarkExplained(const TemplateHypothesis2d& h, int label, Grid* grid) const;
  // With several parts found: each refined again on the blob's boundary points near its own outline but not
  // within kContactBandM of another part's (their contact, where the blob's edge is neither's).
  void RefineAwayFromContacts(const Grid& grid, const std::vector<cv::Point2d>& boundary_W, const TemplateFit2d& fit,
                              const PlanarDetectionParams& params, MultiPartResult* result) const;

  std::vector<cv::Point2d> interior_O_;  // metres, O
  std::vector<cv::Point2d> boundary_O_;
  cv::Point2d deep_O_;    // the deepest interior point
  double depth_m_ = 0.0;  // its distance to the boundary
  double grid_m_ = 0.0;   // grid spacing
  double area_m2_ = 0.0;
  double reach_m_ = 0.0;  // the farthest corner of the template mask from O
  PartTemplate2d template_;
  cv::Mat filled_mask_;  // the template mask with its holes filled (what a part covers)
};

}  // namespace binpick
