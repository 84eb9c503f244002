#include "engine/teach/teach_template_2d.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "engine/teach/surface_reconstruction.h"

namespace binpick {
namespace {

// The mesh's silhouette (`from_mesh`) capped by the seen points above the support: each drawn as a disc of
// point_radius_m, the gaps between them closed over point_gap_m; a pixel stays where both cover it. Poisson's surface
// reaches past the points where a side was seen sparsely (the L joint's short arm end: 4 mm past its last points),
// the points' own noise reaches past the true side (1 mm): the intersection follows the tighter of the two.
absl::StatusOr<PartTemplate2d> CappedByThePoints(const PartTemplate2d& from_mesh, const PointCloud& points_O,
                                                 const Eigen::Hyperplane<double, 3>& support_O,
                                                 const TeachTemplate2dParams& params) {
  cv::Mat seen = cv::Mat::zeros(from_mesh.mask().size(), CV_8UC1);
  const int radius_px = std::max(1, static_cast<int>(std::lround(params.point_radius_m / params.m_per_px)));
  for (const Eigen::Vector3f& p : points_O.points) {
    if (support_O.signedDistance(p.cast<double>()) <= params.clearance_m) continue;
    const cv::Point2d q = from_mesh.OToMask(cv::Point2d(p.x(), p.y()));
    cv::circle(seen, cv::Point(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y))), radius_px,
               cv::Scalar(255), cv::FILLED);
  }
  const int gap_px = 2 * static_cast<int>(std::lround(0.5 * params.point_gap_m / params.m_per_px)) + 1;
  cv::morphologyEx(seen, seen, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {gap_px, gap_px}));
  cv::Mat capped;
  cv::bitwise_and(from_mesh.mask(), seen, capped);
  return PartTemplate2d::FromMask(capped, params.m_per_px, from_mesh.p_mask_O());
}

}  // namespace

absl::StatusOr<PartTemplate2d> TeachTemplate2d(const TriangleMesh& mesh_O, const PointCloud& points_O,
                                               const Eigen::Hyperplane<double, 3>& support_O,
                                               const TeachTemplate2dParams& params) {
  const double tilt_deg = std::acos(std::clamp(support_O.normal().normalized().z(), -1.0, 1.0)) * 180.0 / M_PI;
  if (tilt_deg > params.max_tilt_deg) {
    return absl::FailedPreconditionError(
        absl::StrCat("no 2D template: the support's normal is ", std::round(tilt_deg * 10.0) / 10.0,
                     " deg from O's Z axis (", params.max_tilt_deg,
                     " deg allowed), so O's XY plane is not the plane the part rests on; teach with sensor "
                     "poses whose world Z axis is the table's normal"));
  }
  double trimmed = 0.0;
  const TriangleMesh seen = TrimToSeenSurface(mesh_O, points_O, params.seen_distance_m, &trimmed);
  TriangleMesh above;
  above.vertices = seen.vertices;
  for (const auto& t : seen.triangles) {
    const Eigen::Vector3d centre = (seen.vertices[t[0]] + seen.vertices[t[1]] + seen.vertices[t[2]]) / 3.0;
    if (support_O.signedDistance(centre) > params.clearance_m) above.triangles.push_back(t);
  }
  if (above.triangles.empty()) {
    return absl::InvalidArgumentError("no 2D template: no part of the taught surface lies above its support");
  }
  absl::StatusOr<PartTemplate2d> from_mesh = PartTemplate2d::FromMesh(above, params.m_per_px);
  if (!from_mesh.ok() || !(params.point_radius_m > 0.0)) return from_mesh;
  return CappedByThePoints(*from_mesh, points_O, support_O, params);
}

}  // namespace binpick
