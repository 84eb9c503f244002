#include "engine/pick/belt_gripper_footprint.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <opencv2/imgproc.hpp>

namespace binpick {
namespace {

// Polygon (W, metres) into ROI px through H_IW; false if a point maps to infinity.
bool ToRoiPx(const std::vector<cv::Point2d>& poly_W, const cv::Matx33d& H_IW, const cv::Rect& roi,
             std::vector<cv::Point>* out) {
  out->clear();
  for (const cv::Point2d& p : poly_W) {
    const cv::Vec3d q = H_IW * cv::Vec3d(p.x, p.y, 1.0);
    if (!(std::abs(q[2]) > 1e-12)) return false;
    out->emplace_back(cvRound(q[0] / q[2]) - roi.x, cvRound(q[1] / q[2]) - roi.y);
  }
  return true;
}

double Cross(const cv::Point2d& a, const cv::Point2d& b) { return a.x * b.y - a.y * b.x; }

// Distance of p to the segment [a, b].
double PointSegmentDistanceM(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d ab = b - a;
  const double len2 = ab.dot(ab);
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return cv::norm(p - (a + t * ab));
}

// Distance between the segments [a, b] and [c, d]; 0 when they cross.
double SegmentDistanceM(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c, const cv::Point2d& d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0.0;
  return std::min({PointSegmentDistanceM(a, c, d), PointSegmentDistanceM(b, c, d), PointSegmentDistanceM(c, a, b),
                   PointSegmentDistanceM(d, a, b)});
}

// The parts' filled outlines (ROI px: own_px, and others_W mapped through H_IW) grown by margin_px, as a mask of
// `box` (ROI px). They are drawn margin_px beyond the box before growing: a part whose edge lies just outside the
// box still claims its margin inside it (drawn in the box alone, its rim there was counted as a neighbour's).
cv::Mat PartsWithMarginInBox(const std::vector<cv::Point>& own_px,
                             const std::vector<std::vector<cv::Point2d>>& others_W, const cv::Matx33d& H_IW,
                             const cv::Rect& roi, const cv::Rect& box, int margin_px) {
  const int pad = std::max(margin_px, 0);
  const cv::Rect padded(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad);
  cv::Mat parts = cv::Mat::zeros(padded.size(), CV_8UC1);
  cv::fillPoly(parts, std::vector<std::vector<cv::Point>>{own_px}, cv::Scalar(255), cv::LINE_8, 0, -padded.tl());
  for (const std::vector<cv::Point2d>& other_W : others_W) {
    std::vector<cv::Point> other_px;
    if (!ToRoiPx(other_W, H_IW, roi, &other_px)) continue;
    cv::fillPoly(parts, std::vector<std::vector<cv::Point>>{other_px}, cv::Scalar(255), cv::LINE_8, 0, -padded.tl());
  }
  if (pad > 0) cv::dilate(parts, parts, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * pad + 1, 2 * pad + 1}));
  return parts(cv::Rect(pad, pad, box.width, box.height));
}

}  // namespace

std::vector<cv::Point2d> BeltGripperFootprintT(const TriangleMesh& mesh_T, double slab_m) {
  std::vector<cv::Point2f> pts;
  const double z_min = -slab_m;
  for (const std::array<int32_t, 3>& f : mesh_T.triangles) {
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d a = mesh_T.vertices[f[e]];
      const Eigen::Vector3d b = mesh_T.vertices[f[(e + 1) % 3]];
      if (a.z() >= z_min) pts.emplace_back(static_cast<float>(a.x()), static_cast<float>(a.y()));
      if ((a.z() - z_min) * (b.z() - z_min) < 0) {
        const Eigen::Vector3d c = a + (z_min - a.z()) / (b.z() - a.z()) * (b - a);
        pts.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
      }
    }
  }
  std::vector<cv::Point2d> hull_T;
  if (pts.size() < 3) return hull_T;
  std::vector<cv::Point2f> hull;
  cv::convexHull(pts, hull);
  for (const cv::Point2f& p : hull) hull_T.emplace_back(p.x, p.y);
  return hull_T;
}

std::vector<cv::Point2d> FootprintW(const std::vector<cv::Point2d>& footprint_T, const Eigen::Isometry3d& X_WT) {
  std::vector<cv::Point2d> footprint_W;
  for (const cv::Point2d& p_T : footprint_T) {
    const Eigen::Vector3d p_W = X_WT * Eigen::Vector3d(p_T.x, p_T.y, 0.0);
    footprint_W.emplace_back(p_W.x(), p_W.y());
  }
  return footprint_W;
}

double FootprintGapM(const std::vector<cv::Point2d>& footprint_W, const std::vector<cv::Point2d>& outline_W) {
  if (footprint_W.size() < 3 || outline_W.size() < 3) return 0.0;
  const std::vector<cv::Point2f> foot(footprint_W.begin(), footprint_W.end());
  const std::vector<cv::Point2f> outline(outline_W.begin(), outline_W.end());
  // One inside the other (no edge crossing needed): a vertex of either inside the other.
  if (cv::pointPolygonTest(outline, foot[0], false) >= 0 || cv::pointPolygonTest(foot, outline[0], false) >= 0) {
    return 0.0;
  }
  double gap = INFINITY;
  for (size_t i = 0; i < footprint_W.size(); ++i) {
    const cv::Point2d& a = footprint_W[i];
    const cv::Point2d& b = footprint_W[(i + 1) % footprint_W.size()];
    for (size_t j = 0; j < outline_W.size(); ++j) {
      gap = std::min(gap, SegmentDistanceM(a, b, outline_W[j], outline_W[(j + 1) % outline_W.size()]));
      if (gap <= 0.0) return 0.0;
    }
  }
  return gap;
}

FootprintHit FootprintForeground(const std::vector<cv::Point2d>& footprint_T, const Eigen::Isometry3d& X_WT,
                                 const std::vector<cv::Point2d>& own_outline_W, const cv::Mat& foreground_roi,
                                 const cv::Rect& roi, const cv::Matx33d& H_WI, int margin_px, int grow_px,
                                 const std::vector<std::vector<cv::Point2d>>& others_outline_W) {
  FootprintHit hit;
  const cv::Matx33d H_IW = H_WI.inv();
  const std::vector<cv::Point2d> footprint_W = FootprintW(footprint_T, X_WT);
  std::vector<cv::Point> foot_px, own_px;
  if (footprint_W.size() < 3 || !ToRoiPx(footprint_W, H_IW, roi, &foot_px) ||
      !ToRoiPx(own_outline_W, H_IW, roi, &own_px)) {
    hit.foreground_px = -1;  // cannot be checked: counts as a hit
    return hit;
  }
  const cv::Rect tight = cv::boundingRect(foot_px);
  const cv::Rect box = cv::Rect(tight.x - grow_px, tight.y - grow_px, tight.width + 2 * grow_px,
                                tight.height + 2 * grow_px) &
                       cv::Rect(0, 0, foreground_roi.cols, foreground_roi.rows);
  const cv::Moments m = cv::moments(foot_px);
  hit.centre_I = m.m00 != 0 ? cv::Point2d(m.m10 / m.m00 + roi.x, m.m01 / m.m00 + roi.y) : cv::Point2d(roi.x, roi.y);
  if (box.area() <= 0) return hit;
  cv::Mat foot = cv::Mat::zeros(box.size(), CV_8UC1);
  cv::fillPoly(foot, std::vector<std::vector<cv::Point>>{foot_px}, cv::Scalar(255), cv::LINE_8, 0, -box.tl());
  const cv::Mat own = PartsWithMarginInBox(own_px, others_outline_W, H_IW, roi, box, margin_px);
  if (grow_px > 0) {
    cv::dilate(foot, foot, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * grow_px + 1, 2 * grow_px + 1}));
  }
  cv::Mat under;
  cv::bitwise_and(foot, foreground_roi(box), under);
  cv::bitwise_and(under, ~own, under);
  hit.foreground_px = cv::countNonZero(under);
  return hit;
}

}  // namespace binpick
