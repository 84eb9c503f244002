#include "engine/sim/planar_outline_gap.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace binpick {
namespace {

double Cross(const cv::Point2d& o, const cv::Point2d& a, const cv::Point2d& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

// Do segments pq and rs cross at a point interior to both?
bool ProperlyCross(const cv::Point2d& p, const cv::Point2d& q, const cv::Point2d& r, const cv::Point2d& s) {
  const double d1 = Cross(p, q, r), d2 = Cross(p, q, s), d3 = Cross(r, s, p), d4 = Cross(r, s, q);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

// Even-odd test, strictly inside (points on an edge count as outside).
bool StrictlyInside(const std::vector<cv::Point2d>& poly, const cv::Point2d& p) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const cv::Point2d& a = poly[i];
    const cv::Point2d& b = poly[j];
    if (std::abs(Cross(a, b, p)) < 1e-15 && std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) &&
        std::min(a.y, b.y) <= p.y && p.y <= std::max(a.y, b.y)) {
      return false;  // on the edge
    }
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) inside = !inside;
  }
  return inside;
}

double PointSegmentDistance(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d ab = b - a;
  const double len2 = ab.dot(ab);
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return cv::norm(p - (a + t * ab));
}

// Smallest distance of a vertex of `from` to an edge of `to`.
double VertexToEdges(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to) {
  double best = std::numeric_limits<double>::infinity();
  for (const cv::Point2d& p : from) {
    for (size_t i = 0, j = to.size() - 1; i < to.size(); j = i++) best = std::min(best, PointSegmentDistance(p, to[j], to[i]));
  }
  return best;
}

}  // namespace

bool OutlinesOverlap(const std::vector<cv::Point2d>& a_W, const std::vector<cv::Point2d>& b_W) {
  if (a_W.size() < 3 || b_W.size() < 3) return false;
  for (const cv::Point2d& p : a_W) {
    if (StrictlyInside(b_W, p)) return true;
  }
  for (const cv::Point2d& p : b_W) {
    if (StrictlyInside(a_W, p)) return true;
  }
  for (size_t i = 0, j = a_W.size() - 1; i < a_W.size(); j = i++) {
    for (size_t k = 0, l = b_W.size() - 1; k < b_W.size(); l = k++) {
      if (ProperlyCross(a_W[j], a_W[i], b_W[l], b_W[k])) return true;
    }
  }
  return false;
}

double OutlineGapM(const std::vector<cv::Point2d>& a_W, const std::vector<cv::Point2d>& b_W) {
  if (OutlinesOverlap(a_W, b_W)) return 0.0;
  return std::min(VertexToEdges(a_W, b_W), VertexToEdges(b_W, a_W));
}

}  // namespace binpick
