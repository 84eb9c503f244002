#include "engine/sim/part_support.h"

#include <algorithm>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace binpick {

absl::StatusOr<std::vector<Eigen::Vector3d>> SupportPoints(
    const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O, const Eigen::Isometry3d& X_BO,
    const Eigen::AlignedBox3d& bounds_B, const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts,
    double reach) {
  std::vector<Eigen::Vector3d> support;
  absl::Status cast = CastVerticalContactRays(
      part_mesh_O, samples_O, X_BO, bounds_B, obstacles, obstacle_parts, reach,
      [&support](const Eigen::Vector3f& origin_B, float) { support.push_back(origin_B.cast<double>()); });
  if (!cast.ok()) return cast;
  return support;
}

SupportTest TestSupport(const std::vector<Eigen::Vector3d>& support_B, const Eigen::Vector2d& p_xy, double margin) {
  SupportTest result;
  std::vector<cv::Point2f> points;
  for (const auto& s : support_B) points.emplace_back(static_cast<float>(s.x()), static_cast<float>(s.y()));
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  const auto nearest_on_segment = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return Eigen::Vector2d(a + t * ab);
  };
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < hull.size(); ++k) {
    const Eigen::Vector2d a(hull[k].x, hull[k].y);
    const Eigen::Vector2d b(hull[(k + 1) % hull.size()].x, hull[(k + 1) % hull.size()].y);
    const Eigen::Vector2d q = nearest_on_segment(a, b, p_xy);
    if ((q - p_xy).norm() < best) best = (q - p_xy).norm(), result.nearest = q;
  }
  result.inside = best <= margin ||
                  (hull.size() >= 3 && cv::pointPolygonTest(hull, cv::Point2f(static_cast<float>(p_xy.x()),
                                                                              static_cast<float>(p_xy.y())),
                                                            false) > 0);
  double nearest_support = std::numeric_limits<double>::infinity();
  for (const auto& s : support_B) {
    const double d = (s.head<2>() - result.nearest).norm();
    if (d < nearest_support) nearest_support = d, result.pivot_z = s.z();
  }
  return result;
}

}  // namespace binpick
