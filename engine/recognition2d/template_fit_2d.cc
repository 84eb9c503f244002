#include "engine/recognition2d/template_fit_2d.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "engine/geometry/angles.h"

namespace binpick {
namespace {

constexpr int kFillShift = 4;  // sub-pixel bits of the IoU rasterisation

// p_O of a robot-plane point under hypothesis h.
inline cv::Point2d ToO(const TemplateHypothesis2d& h, const cv::Point2d& p_W) {
  const double c = std::cos(h.yaw), s = std::sin(h.yaw);
  const cv::Point2d d = p_W - h.t_W;
  const double y = -s * d.x + c * d.y;
  return {c * d.x + s * d.y, h.mirrored ? -y : y};
}

// Bilinear sample of a CV_32F field with its gradient (per pixel); outside the grid the field continues with
// slope 1 away from the border.
inline void SampleField(const cv::Mat& f, double x, double y, double* value, double* gx, double* gy) {
  const double xmax = f.cols - 1.001, ymax = f.rows - 1.001;
  const double cx = std::clamp(x, 0.0, xmax), cy = std::clamp(y, 0.0, ymax);
  const int x0 = static_cast<int>(cx), y0 = static_cast<int>(cy);
  const double fx = cx - x0, fy = cy - y0;
  const float* r0 = f.ptr<float>(y0);
  const float* r1 = f.ptr<float>(y0 + 1);
  const double v00 = r0[x0], v10 = r0[x0 + 1], v01 = r1[x0], v11 = r1[x0 + 1];
  *value = (v00 * (1 - fx) + v10 * fx) * (1 - fy) + (v01 * (1 - fx) + v11 * fx) * fy;
  *gx = (v10 - v00) * (1 - fy) + (v11 - v01) * fy;
  *gy = (v01 - v00) * (1 - fx) + (v11 - v10) * fx;
  const double ox = x - cx, oy = y - cy;
  if (ox != 0.0 || oy != 0.0) {
    const double out = std::hypot(ox, oy);
    *value += out;
    *gx = ox / out;
    *gy = oy / out;
  }
}

// Signed distance (template px) to the silhouette boundary, zero on the pixel edges, negative inside.
cv::Mat SignedDistanceField(const cv::Mat& mask) {
  cv::Mat inside_dist, outside_dist;
  cv::distanceTransform(mask, inside_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(255 - mask, outside_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::Mat sdf(mask.size(), CV_32F);
  for (int v = 0; v < mask.rows; ++v) {
    const uchar* m = mask.ptr<uchar>(v);
    const float* in = inside_dist.ptr<float>(v);
    const float* out = outside_dist.ptr<float>(v);
    float* o = sdf.ptr<float>(v);
    for (int u = 0; u < mask.cols; ++u) o[u] = m[u] ? -(in[u] - 0.5f) : (out[u] - 0.5f);
  }
  return sdf;
}

// Is the template's minimum-area-rectangle orientation ill-defined? Rectangle area as a function of angle must
// rise by >= 3 % within 10 deg of its minimum; otherwise (round parts) dense candidates are used.
bool RectangleOrientationIllDefined(const std::vector<cv::Point2d>& boundary_O) {
  std::vector<cv::Point2f> pts, hull;
  for (const cv::Point2d& p : boundary_O) pts.emplace_back(p);
  cv::convexHull(pts, hull);
  const auto rect_area = [&](double a) {
    const double c = std::cos(a), sn = std::sin(a);
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (const cv::Point2f& p : hull) {
      const double x = c * p.x + sn * p.y, y = -sn * p.x + c * p.y;
      x0 = std::min(x0, x); x1 = std::max(x1, x); y0 = std::min(y0, y); y1 = std::max(y1, y);
    }
    return (x1 - x0) * (y1 - y0);
  };
  double best_a = 0, best_area = 1e300;
  for (int i = 0; i < 180; ++i) {
    const double a = i * 0.5 * kDegToRad;
    if (const double ar = rect_area(a); ar < best_area) { best_area = ar; best_a = a; }
  }
  double min_rise = 1e300;
  for (int i = 20; i <= 160; ++i) {
    min_rise = std::min(min_rise, rect_area(best_a + i * 0.5 * kDegToRad) / best_area - 1);
  }
  return min_rise < 0.03;
}

}  // namespace

TemplateFit2d TemplateFit2d::Build(const PartTemplate2d& part_template) {
  TemplateFit2d fit;
  fit.template_ = part_template;
  const cv::Mat& mask = part_template.mask();
  const double s = part_template.m_per_px();
  // IoU grid: the template resampled so that it spans about 80 px (cheap to rasterise blobs into).
  const cv::Size2f rect_size = part_template.min_area_rect_O().size;
  const double diameter_m = std::hypot(rect_size.width, rect_size.height);
  const int k = std::max(1, static_cast<int>(std::floor(diameter_m / (80.0 * s))));
  fit.iou_m_per_px_ = s * k;
  cv::Mat coarse;
  cv::resize(mask, coarse, cv::Size((mask.cols + k - 1) / k, (mask.rows + k - 1) / k), 0, 0, cv::INTER_AREA);
  fit.iou_mask_ = coarse >= 128;
  fit.iou_p_O_ = (part_template.p_mask_O() + cv::Point2d(0.5, 0.5)) * (1.0 / k) - cv::Point2d(0.5, 0.5);
  fit.iou_area_px_ = cv::countNonZero(fit.iou_mask_);
  fit.sdf_ = SignedDistanceField(mask);
  double sdf_min = 0.0;
  cv::minMaxLoc(fit.sdf_, &sdf_min);
  fit.half_thickness_m_ = (0.5 - sdf_min) * s;
  fit.dense_candidates_ = RectangleOrientationIllDefined(part_template.boundary_O());
  const cv::Moments m = cv::moments(mask, true);
  fit.centroid_T_ = part_template.MaskToO(cv::Point2d(m.m10 / m.m00, m.m01 / m.m00));
  return fit;
}

double TemplateFit2d::Iou(const PlanarBlob& blob, const TemplateHypothesis2d& h) const {
  std::vector<std::vector<cv::Point>> rings_px(blob.rings_W.size());
  const double scale = (1 << kFillShift) / iou_m_per_px_;
  for (size_t r = 0; r < blob.rings_W.size(); ++r) {
    rings_px[r].reserve(blob.rings_W[r].size());
    for (const cv::Point2d& p_W : blob.rings_W[r]) {
      const cv::Point2d p = ToO(h, p_W) * scale + iou_p_O_ * (1 << kFillShift);
      rings_px[r].emplace_back(cvRound(p.x), cvRound(p.y));
    }
  }
  cv::Mat canvas = cv::Mat::zeros(iou_mask_.size(), CV_8UC1);
  cv::fillPoly(canvas, rings_px, cv::Scalar(255), cv::LINE_8, kFillShift);
  // The canvas's pixels and those it shares with the template, in one pass (both masks are 0 / 255).
  int inter_px = 0, canvas_px = 0;
  for (int v = 0; v < canvas.rows; ++v) {
    const uchar* a = canvas.ptr<uchar>(v);
    const uchar* b = iou_mask_.ptr<uchar>(v);
    for (int u = 0; u < canvas.cols; ++u) {
      canvas_px += a[u] != 0;
      inter_px += (a[u] & b[u]) != 0;
    }
  }
  const double inter = inter_px;
  // The blob's area from its polygon (also counts any part outside the canvas), or its raster count if the
  // rasterisation came out larger, so that IoU <= 1.
  const double blob_px = std::max(blob.area_m2 / (iou_m_per_px_ * iou_m_per_px_), static_cast<double>(canvas_px));
  return inter / std::max(1.0, blob_px + iou_area_px_ - inter);
}

TemplateHypothesis2d TemplateFit2d::Refine(const std::vector<cv::Point2d>& pts_W, TemplateHypothesis2d h,
                                           int iterations) const {
  const double huber_m = 1e-3;
  const double s_T = template_.m_per_px();
  const double to_mask = 1.0 / s_T;  // OToMask's scale, as PartTemplate2d::OToMask computes it
  const cv::Point2d p_mask_O = template_.p_mask_O();
  for (int it = 0; it < iterations; ++it) {
    // The normal equations, element by element in the order cv::Matx would sum them (w * J * J^T, w * r * J), so
    // that the result is the same to the bit; written out because the Matx temporaries cost a third of the fit.
    double JtJ[3][3] = {};
    double Jtr[3] = {};
    const double c = std::cos(h.yaw), s = std::sin(h.yaw);
    const double my = h.mirrored ? -1.0 : 1.0;
    for (const cv::Point2d& p_W : pts_W) {
      const double dx = p_W.x - h.t_W.x, dy = p_W.y - h.t_W.y;
      const double px_O = c * dx + s * dy, py_O = my * (-s * dx + c * dy);
      double val, gx, gy;
      SampleField(sdf_, px_O * to_mask + p_mask_O.x, py_O * to_mask + p_mask_O.y, &val, &gx, &gy);
      const double r = val * s_T;  // metres
      // d p_O / d(tx, ty, yaw)
      const double dpx[3] = {-c, -s, -s * dx + c * dy};
      const double dpy[3] = {my * s, my * -c, my * (-c * dx - s * dy)};
      const double J[3] = {gx * dpx[0] + gy * dpy[0], gx * dpx[1] + gy * dpy[1], gx * dpx[2] + gy * dpy[2]};
      const double w = std::abs(r) <= huber_m ? 1.0 : huber_m / std::abs(r);
      const double wr = w * r;
      for (int i = 0; i < 3; ++i) {
        const double wJ = w * J[i];
        for (int j = 0; j < 3; ++j) JtJ[i][j] += wJ * J[j];
        Jtr[i] += wr * J[i];
      }
    }
    cv::Matx33d A;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) A(i, j) = JtJ[i][j];
      A(i, i) *= 1.0 + 1e-6;
    }
    cv::Vec3d delta;
    if (!cv::solve(A, -cv::Vec3d(Jtr[0], Jtr[1], Jtr[2]), delta, cv::DECOMP_CHOLESKY)) break;
    const double max_step = 5e-3;  // metres / radians-times-metre sanity cap
    if (std::hypot(delta[0], delta[1]) > max_step || std::abs(delta[2]) > 0.2) break;
    h.t_W += cv::Point2d(delta[0], delta[1]);
    h.yaw += delta[2];
    if (std::hypot(delta[0], delta[1]) < 1e-7 && std::abs(delta[2]) < 1e-6) break;
  }
  double sum2 = 0;
  for (const cv::Point2d& p_W : pts_W) {
    const cv::Point2d m = template_.OToMask(ToO(h, p_W));
    double val, gx, gy;
    SampleField(sdf_, m.x, m.y, &val, &gx, &gy);
    sum2 += val * val;
  }
  h.rms_m = std::sqrt(sum2 / std::max<size_t>(1, pts_W.size())) * s_T;
  return h;
}

double TemplateFit2d::SignedDistanceM(const TemplateHypothesis2d& h, const cv::Point2d& p_W) const {
  const cv::Point2d m = template_.OToMask(ToO(h, p_W));
  double val, gx, gy;
  SampleField(sdf_, m.x, m.y, &val, &gx, &gy);
  return val * template_.m_per_px();
}

std::vector<TemplateHypothesis2d> TemplateFit2d::Candidates(const PlanarBlob& blob, const cv::RotatedRect& rect_W,
                                                            const PlanarDetectionParams& params) const {
  const cv::RotatedRect& rect_T = template_.min_area_rect_O();
  std::vector<TemplateHypothesis2d> candidates;
  for (int mirrored = 0; mirrored <= (params.allow_mirrored ? 1 : 0); ++mirrored) {
    const double base = dense_candidates_
                            ? 0.0
                            : (rect_W.angle + (mirrored ? rect_T.angle : -rect_T.angle)) * kDegToRad;
    const double step = dense_candidates_ ? params.dense_candidate_step_deg * kDegToRad : kPi / 2;
    const int n = dense_candidates_ ? static_cast<int>(std::round(2 * kPi / step)) : 4;
    for (int k = 0; k < n; ++k) {
      TemplateHypothesis2d h;
      h.mirrored = mirrored != 0;
      h.yaw = WrapAngle(base + k * step);
      const double c = std::cos(h.yaw), s = std::sin(h.yaw);
      const cv::Point2d mc(centroid_T_.x, h.mirrored ? -centroid_T_.y : centroid_T_.y);
      h.t_W = blob.centroid_W - cv::Point2d(c * mc.x - s * mc.y, s * mc.x + c * mc.y);
      h.iou = Iou(blob, h);
      candidates.push_back(h);
    }
  }
  return candidates;
}

TemplateHypothesis2d TemplateFit2d::Fit(const PlanarBlob& blob, const cv::RotatedRect& rect_W,
                                        const PlanarDetectionParams& params) const {
  std::vector<TemplateHypothesis2d> candidates = Candidates(blob, rect_W, params);
  std::sort(candidates.begin(), candidates.end(),
            [](const TemplateHypothesis2d& a, const TemplateHypothesis2d& b) { return a.iou > b.iou; });
  // Refine the two best (they can be close for near-symmetric parts) and keep the better.
  std::vector<cv::Point2d> pts_W;
  for (const auto& ring : blob.rings_W) pts_W.insert(pts_W.end(), ring.begin(), ring.end());
  TemplateHypothesis2d best;
  best.iou = -1;
  for (size_t c = 0; c < std::min<size_t>(2, candidates.size()); ++c) {
    TemplateHypothesis2d h = Refine(pts_W, candidates[c], params.refine_iterations);
    h.iou = Iou(blob, h);
    if (h.iou > best.iou + 1e-9) best = h;
  }
  return best;
}

}  // namespace binpick
