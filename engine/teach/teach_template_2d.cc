#include "engine/teach/teach_template_2d.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/teach/surface_reconstruction.h"

namespace binpick {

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
  return PartTemplate2d::FromMesh(above, params.m_per_px);
}

}  // namespace binpick
