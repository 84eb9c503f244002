#pragma once
// TeachTemplate2d: the 2D template of a part taught from scans (issue 21 item 3): the silhouette of the taught
// surface as a camera above sees the part resting on its support, i.e. the surface above the support plane
// (what Poisson guessed below the points' lowest edge is left out: the scans lose the last plane_clearance of the
// part above the table) projected along the support's normal onto O's XY plane (PartTemplate2d). It exists only
// where O's XY plane is the support: with sensor poses whose world Z is the table's normal (O = W). Without poses O
// is the first sensor's frame, whose Z looks down at the part obliquely, and the server's fallback (the mesh's
// silhouette along O's Z) would be a tilted view. Stateless free function; thread-safe.

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition2d/part_template_2d.h"

namespace binpick {

struct TeachTemplate2dParams {
  double m_per_px = 0.00025;        // mask resolution (the server's template resolution for meshes)
  double clearance_m = 0.003;       // triangles whose centre is at most this far above the support are left out
  double max_tilt_deg = 5.0;        // O's Z may differ from the support's normal by this much
  double seen_distance_m = 0.0015;  // triangles farther from every scan point are left out (about the resampling)
  // The silhouette is capped by the seen points above the clearance, each a disc of point_radius_m, the gaps between
  // them closed over point_gap_m (more than the resampling step); 0: the mesh's silhouette alone (before session 12).
  double point_radius_m = 0.0005;
  double point_gap_m = 0.004;
};

// The template of mesh_O (O, metres) resting on support_O (O, normal toward the part), from the triangles within
// seen_distance_m of a point of points_O (the merged scan points) only: the stored surface keeps Poisson's skirt
// within 4 mm of the points below the lowest seen edge, which widened the L joint's silhouette by 2.4 mm a side.
// The silhouette is then capped by the points themselves (point_radius_m): a pixel is kept only within the closed
// cover of the points' discs. FailedPrecondition when the support's normal is more than max_tilt_deg from O's +Z;
// InvalidArgument when nothing seen lies above the clearance.
absl::StatusOr<PartTemplate2d> TeachTemplate2d(const TriangleMesh& mesh_O, const PointCloud& points_O,
                                               const Eigen::Hyperplane<double, 3>& support_O,
                                               const TeachTemplate2dParams& params = {});

}  // namespace binpick
