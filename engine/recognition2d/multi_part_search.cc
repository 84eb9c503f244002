#include "engine/recognition2d/multi_part_search.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "engine/geometry/angles.h"

namespace binpick {

namespace {

constexpr double kMinInside = 0.93;                 // of a candidate's interior samples inside the blob
constexpr double kMinNew = 0.5;                     // of them not explained by parts found before
constexpr double kSupportTolM = 0.0015;             // a boundary sample within this of a blob edge is supported
constexpr double kRefineBandM[2] = {0.004, 0.002};  // blob boundary points used to refine a part: this near its
                                                    // boundary (first pass, second pass)
constexpr double kContactBandM = 0.0015;  // blob boundary this near another found part's outline: their contact
constexpr double kOverlapShare = 0.006;   // of a part's area shared with another: overlapping
constexpr double kLeftoverShare = 0.3;    // unexplained area (of a part's) worth another search
constexpr int kMaxParts = 4;
constexpr double kYawStepRad = 5.0 * kDegToRad;
constexpr int kPositionStride = 2;  // grid cells between candidate positions
constexpr int kScreenSamples = 24;  // interior samples checked first; more than 1 outside rejects at once

// The candidate orientations of the search: yaw k * kYawStepRad (wrapped) with its cosine and sine, evaluated
// once per search instead of once per candidate position (the same values: the same yaw).
struct CandidateYaw {
  double yaw, c, s;
};

std::vector<CandidateYaw> CandidateYaws() {
  std::vector<CandidateYaw> yaws;
  const int n = static_cast<int>(std::round(2 * kPi / kYawStepRad));
  for (int k = 0; k < n; ++k) {
    const double yaw = WrapAngle(k * kYawStepRad);
    yaws.push_back({yaw, std::cos(yaw), std::sin(yaw)});
  }
  return yaws;
}

// The offsets (cells) whose distance, as the precise distance transform gives it in metres less half a cell, is
// within tol_m: the blob's edge band outside the blob is the blob dilated by them (one dilation instead of a
// second distance transform of the whole grid).
cv::Mat EdgeBandKernel(double spacing_m, double tol_m) {
  const int r = static_cast<int>(std::ceil(tol_m / spacing_m + 0.5)) + 1;
  cv::Mat kernel = cv::Mat::zeros(2 * r + 1, 2 * r + 1, CV_8UC1);
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const float d_m = std::sqrt(static_cast<float>(dx * dx + dy * dy)) * static_cast<float>(spacing_m);
      kernel.at<uchar>(dy + r, dx + r) = d_m - static_cast<float>(0.5 * spacing_m) <= tol_m ? 1 : 0;
    }
  }
  return kernel;
}

// The grid cells within kSupportTolM of the blob's edge: inside, less than the tolerance deep (less half a cell);
// outside, the blob dilated by the cells as near (what a second distance transform, of the background, would give).
// inside: CV_8UC1 (255 = blob), depth_m: its inside distance (CV_32F, metres).
cv::Mat NearEdgeCells(const cv::Mat& inside, const cv::Mat& depth_m, double spacing_m) {
  cv::Mat band_outside;
  cv::dilate(inside, band_outside, EdgeBandKernel(spacing_m, kSupportTolM), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
             cv::Scalar(0));
  cv::Mat near_edge = cv::Mat::zeros(inside.size(), CV_8UC1);
  const float half_cell = static_cast<float>(0.5 * spacing_m);
  for (int v = 0; v < inside.rows; ++v) {
    const uchar* in = inside.ptr<uchar>(v);
    const uchar* band = band_outside.ptr<uchar>(v);
    const float* depth = depth_m.ptr<float>(v);
    uchar* near = near_edge.ptr<uchar>(v);
    for (int u = 0; u < inside.cols; ++u) {
      near[u] = (in[u] ? depth[u] - half_cell <= kSupportTolM : band[u] != 0) ? 255 : 0;
    }
  }
  return near_edge;
}

}  // namespace

// A hypothesis with its rotation evaluated once: p_W = t_W + R(yaw) * diag(1, +-1) * p_O.
struct MultiPartSearch::Posed {
  explicit Posed(const TemplateHypothesis2d& h)
      : t(h.t_W), c(std::cos(h.yaw)), s(std::sin(h.yaw)), my(h.mirrored ? -1.0 : 1.0) {}
  Posed(const cv::Point2d& t_W, double cos_yaw, double sin_yaw, bool mirrored)
      : t(t_W), c(cos_yaw), s(sin_yaw), my(mirrored ? -1.0 : 1.0) {}
  cv::Point2d operator()(const cv::Point2d& p_O) const {
    const double y = my * p_O.y;
    return {t.x + c * p_O.x - s * y, t.y + s * p_O.x + c * y};
  }
  cv::Point2d t;
  double c, s, my;
};

// The blob on a grid in W: cell (u, v) covers origin_W + (u, v) * spacing.
struct MultiPartSearch::Grid {
  cv::Point2d origin_W;
  double spacing = 0.0;
  cv::Mat inside;     // CV_8UC1, 255 = blob
  cv::Mat depth_m;    // CV_32F, inside distance to the background, metres (0 outside)
  cv::Mat near_edge;  // CV_8UC1, 255 = within kSupportTolM of the blob's edge (either side)
  cv::Mat explained;  // CV_8UC1, bit k = covered by found part k
  bool Cell(const cv::Point2d& p_W, cv::Point* cell) const {
    const cv::Point2d q = (p_W - origin_W) * (1.0 / spacing);
    *cell = cv::Point(cvRound(q.x), cvRound(q.y));
    return cell->x >= 0 && cell->y >= 0 && cell->x < inside.cols && cell->y < inside.rows;
  }
};

MultiPartSearch MultiPartSearch::Build(const PartTemplate2d& part_template) {
  MultiPartSearch s;
  s.template_ = part_template;
  const cv::Mat& mask = part_template.mask();
  // The silhouette with its holes filled: what a part covers of a blob (a washer's hole is its own, not a leftover).
  std::vector<std::vector<cv::Point>> outer;
  cv::findContours(mask.clone(), outer, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  s.filled_mask_ = cv::Mat::zeros(mask.size(), CV_8UC1);
  cv::drawContours(s.filled_mask_, outer, -1, cv::Scalar(255), cv::FILLED);
  const double m_per_px = part_template.m_per_px();
  const cv::Size2f rect = part_template.min_area_rect_O().size;
  s.grid_m_ = std::hypot(rect.width, rect.height) / 100.0;
  s.area_m2_ = part_template.area_m2();
  cv::Mat dist;
  cv::distanceTransform(mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  double max_dist = 0;
  cv::Point deepest;
  cv::minMaxLoc(dist, nullptr, &max_dist, nullptr, &deepest);
  s.deep_O_ = part_template.MaskToO(cv::Point2d(deepest));
  s.depth_m_ = max_dist * m_per_px;
  const int pixels = cv::countNonZero(mask);
  const int step = std::max(1, static_cast<int>(std::sqrt(pixels / 150.0)));
  for (int v = step / 2; v < mask.rows; v += step) {
    for (int u = step / 2; u < mask.cols; u += step) {
      if (mask.at<uchar>(v, u)) s.interior_O_.push_back(part_template.MaskToO(cv::Point2d(u, v)));
    }
  }
  const std::vector<cv::Point2d>& boundary = part_template.boundary_O();
  const size_t bstep = std::max<size_t>(1, boundary.size() / 120);
  for (size_t i = 0; i < boundary.size(); i += bstep) s.boundary_O_.push_back(boundary[i]);
  for (const cv::Point2d& corner :
       {cv::Point2d(-0.5, -0.5), cv::Point2d(mask.cols + 0.5, -0.5), cv::Point2d(-0.5, mask.rows + 0.5),
        cv::Point2d(mask.cols + 0.5, mask.rows + 0.5)}) {
    const cv::Point2d p_O = part_template.MaskToO(corner);
    s.reach_m_ = std::max(s.reach_m_, std::hypot(p_O.x, p_O.y));
  }
  return s;
}

double MultiPartSearch::Inside(const Grid& grid, const Posed& to_W, bool need_new, double* new_fraction) const {
  const int n = static_cast<int>(interior_O_.size());
  const int max_out = static_cast<int>((1.0 - kMinInside) * n);
  int out = 0, fresh = 0;
  if (need_new) {  // quick screen on every k-th sample
    const size_t k = std::max<size_t>(1, interior_O_.size() / kScreenSamples);
    int screen_out = 0;
    for (size_t i = 0; i < interior_O_.size(); i += k) {
      cv::Point c;
      screen_out += !(grid.Cell(to_W(interior_O_[i]), &c) && grid.inside.at<uchar>(c) != 0);
      if (screen_out > 1) return 0.0;
    }
  }
  for (const cv::Point2d& p_O : interior_O_) {
    cv::Point c;
    const bool in = grid.Cell(to_W(p_O), &c) && grid.inside.at<uchar>(c) != 0;
    if (!in && ++out > max_out && need_new) return 0.0;  // early exit: it leaves the blob
    fresh += in && grid.explained.at<uchar>(c) == 0;
  }
  *new_fraction = static_cast<double>(fresh) / n;
  return 1.0 - static_cast<double>(out) / n;
}

double MultiPartSearch::Support(const Grid& grid, const Posed& to_W) const {
  int supported = 0;
  for (const cv::Point2d& p_O : boundary_O_) {
    cv::Point c;
    supported += grid.Cell(to_W(p_O), &c) && grid.near_edge.at<uchar>(c) != 0;
  }
  return static_cast<double>(supported) / std::max<size_t>(1, boundary_O_.size());
}

FoundPart2d MultiPartSearch::BestCandidate(const Grid& grid, const PlanarDetectionParams& params) const {
  FoundPart2d best;
  best.support = -1.0;
  const float min_depth = static_cast<float>(depth_m_ - 1.5 * grid.spacing);
  const std::vector<CandidateYaw> yaws = CandidateYaws();
  // The deepest point turned by each candidate orientation and face (where it lies from O), once per search.
  std::vector<cv::Point2d> deep_W[2];
  for (int mirrored = 0; mirrored <= 1; ++mirrored) {
    for (const CandidateYaw& y : yaws) deep_W[mirrored].push_back(Posed({0, 0}, y.c, y.s, mirrored != 0)(deep_O_));
  }
  for (int v = 0; v < grid.inside.rows; v += kPositionStride) {
    for (int u = 0; u < grid.inside.cols; u += kPositionStride) {
      if (grid.depth_m.at<float>(v, u) < min_depth) continue;
      const cv::Point2d anchor_W = grid.origin_W + cv::Point2d(u, v) * grid.spacing;
      for (int mirrored = 0; mirrored <= (params.allow_mirrored ? 1 : 0); ++mirrored) {
        for (size_t k = 0; k < yaws.size(); ++k) {
          const Posed to_W(anchor_W - deep_W[mirrored][k], yaws[k].c, yaws[k].s, mirrored != 0);
          double fresh = 0;
          if (Inside(grid, to_W, true, &fresh) < kMinInside || fresh < kMinNew) continue;
          const double support = Support(grid, to_W);
          if (support <= best.support) continue;
          TemplateHypothesis2d h;
          h.mirrored = mirrored != 0;
          h.yaw = yaws[k].yaw;
          h.t_W = to_W.t;
          best = FoundPart2d{h, 0.0, support, false};
        }
      }
    }
  }
  return best;
}

void MultiPartSearch::MarkExplained(const TemplateHypothesis2d& h, int label, Grid* grid) const {
  const cv::Mat& mask = filled_mask_;
  const double c = std::cos(h.yaw), s = std::sin(h.yaw);
  // Only the cells within the template's reach of O can map into its mask.
  const cv::Point2d o = (h.t_W - grid->origin_W) * (1.0 / grid->spacing);
  const double reach = reach_m_ / grid->spacing + 1.0;
  const int u0 = std::max(0, static_cast<int>(std::floor(o.x - reach)));
  const int v0 = std::max(0, static_cast<int>(std::floor(o.y - reach)));
  const int u1 = std::min(grid->inside.cols - 1, static_cast<int>(std::ceil(o.x + reach)));
  const int v1 = std::min(grid->inside.rows - 1, static_cast<int>(std::ceil(o.y + reach)));
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const cv::Point2d d = grid->origin_W + cv::Point2d(u, v) * grid->spacing - h.t_W;
      const double y = -s * d.x + c * d.y;
      const cv::Point2d m = template_.OToMask(cv::Point2d(c * d.x + s * d.y, h.mirrored ? -y : y));
      const int mu = cvRound(m.x), mv = cvRound(m.y);
      if (mu >= 0 && mv >= 0 && mu < mask.cols && mv < mask.rows && mask.at<uchar>(mv, mu)) {
        grid->explained.at<uchar>(v, u) |= static_cast<uchar>(1 << label);
      }
    }
  }
}

void MultiPartSearch::RefineAwayFromContacts(const Grid& grid, const std::vector<cv::Point2d>& boundary_W,
                                             const TemplateFit2d& fit, const PlanarDetectionParams& params,
                                             MultiPartResult* result) const {
  if (result->parts.size() < 2) return;
  std::vector<TemplateHypothesis2d> refined;
  for (size_t i = 0; i < result->parts.size(); ++i) {
    const TemplateHypothesis2d& h = result->parts[i].h;
    std::vector<cv::Point2d> own;
    for (const cv::Point2d& p : boundary_W) {
      if (std::abs(fit.SignedDistanceM(h, p)) > kRefineBandM[1]) continue;
      bool contact = false;
      for (size_t j = 0; j < result->parts.size() && !contact; ++j) {
        contact = j != i && std::abs(fit.SignedDistanceM(result->parts[j].h, p)) <= kContactBandM;
      }
      if (!contact) own.push_back(p);
    }
    refined.push_back(own.size() < 10 ? h : fit.Refine(own, h, params.refine_iterations));
  }
  for (size_t i = 0; i < refined.size(); ++i) {
    double fresh = 0;
    const double inside = Inside(grid, Posed(refined[i]), false, &fresh);
    if (inside < kMinInside) continue;
    FoundPart2d& part = result->parts[i];
    part.h = refined[i];
    part.h.iou = -1;
    part.inside = inside;
    part.support = Support(grid, Posed(part.h));
  }
}

MultiPartResult MultiPartSearch::Search(const PlanarBlob& blob, const TemplateFit2d& fit,
                                        const PlanarDetectionParams& params, double min_support) const {
  MultiPartResult result;
  if (blob.rings_W.empty() || interior_O_.empty()) return result;
  // The grid over the blob's bounding box, 3 cells of margin.
  cv::Point2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const cv::Point2d& p : blob.rings_W[0]) {
    lo = cv::Point2d(std::min(lo.x, p.x), std::min(lo.y, p.y));
    hi = cv::Point2d(std::max(hi.x, p.x), std::max(hi.y, p.y));
  }
  const cv::Rect2d box(lo, hi);  // metres (cv::boundingRect would round to whole metres)
  Grid grid;
  grid.spacing = grid_m_;
  grid.origin_W = cv::Point2d(box.x, box.y) - cv::Point2d(3, 3) * grid_m_;
  const cv::Size size(static_cast<int>(std::ceil(box.width / grid_m_)) + 7,
                      static_cast<int>(std::ceil(box.height / grid_m_)) + 7);
  grid.inside = cv::Mat::zeros(size, CV_8UC1);
  std::vector<std::vector<cv::Point>> rings_cells;
  for (const auto& ring : blob.rings_W) {
    std::vector<cv::Point> r;
    for (const cv::Point2d& p : ring) {
      const cv::Point2d q = (p - grid.origin_W) * (16.0 / grid_m_);
      r.emplace_back(cvRound(q.x), cvRound(q.y));
    }
    rings_cells.push_back(std::move(r));
  }
  cv::fillPoly(grid.inside, rings_cells, cv::Scalar(255), cv::LINE_8, 4);
  cv::distanceTransform(grid.inside, grid.depth_m, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  grid.depth_m *= grid_m_;
  grid.near_edge = NearEdgeCells(grid.inside, grid.depth_m, grid_m_);
  grid.explained = cv::Mat::zeros(size, CV_8UC1);

  std::vector<cv::Point2d> boundary_W;
  for (const auto& ring : blob.rings_W) boundary_W.insert(boundary_W.end(), ring.begin(), ring.end());
  for (int k = 0; k < kMaxParts; ++k) {
    FoundPart2d found = BestCandidate(grid, params);
    if (found.support < 0) break;
    for (const double band_m : kRefineBandM) {
      std::vector<cv::Point2d> near;
      for (const cv::Point2d& p : boundary_W) {
        if (std::abs(fit.SignedDistanceM(found.h, p)) <= band_m) near.push_back(p);
      }
      if (near.size() < 10) break;
      found.h = fit.Refine(near, found.h, params.refine_iterations);
    }
    double fresh = 0;
    found.inside = Inside(grid, Posed(found.h), false, &fresh);
    found.support = Support(grid, Posed(found.h));
    found.h.iou = -1;
    if (found.inside < kMinInside || found.support < min_support) break;
    MarkExplained(found.h, k, &grid);
    result.parts.push_back(found);
    const double unexplained = cv::countNonZero(grid.inside & (grid.explained == 0)) * grid_m_ * grid_m_;
    result.unexplained_area_m2 = unexplained;
    if (unexplained < kLeftoverShare * area_m2_) break;
  }
  if (result.parts.empty()) result.unexplained_area_m2 = blob.area_m2;
  RefineAwayFromContacts(grid, boundary_W, fit, params, &result);
  for (size_t i = 0; i < result.parts.size(); ++i) {
    for (size_t j = i + 1; j < result.parts.size(); ++j) {
      const uchar both = static_cast<uchar>((1 << i) | (1 << j));
      const cv::Mat shared_cells = (grid.explained & both) == both;
      const double shared = cv::countNonZero(shared_cells) * grid_m_ * grid_m_;
      // Two parts in contact share a sliver along their contact line through the poses' error (<= 1.1 % of a
      // part in the eval, never a cell off that line); a part lying on another shares a patch (>= 1.7 %, with
      // cells inside it).
      cv::Mat inner_cells;
      cv::erode(shared_cells, inner_cells, cv::Mat());
      if (shared > kOverlapShare * area_m2_ && cv::countNonZero(inner_cells) > 0) {
        result.parts[i].overlapped = result.parts[j].overlapped = true;
      }
    }
  }
  return result;
}

}  // namespace binpick
