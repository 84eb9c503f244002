#pragma once
// The support of a part resting in the bin, for settling's tipping test: where the part touches what is under it,
// and whether its centre of mass, seen from above, lies over the convex hull of those points (the support
// polygon). In the bin frame B (+Z up). Free functions; thread-safe (the scenes are only read).

#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/mesh/embree_scene.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/contact_search.h"

namespace binpick {

// Where the part at X_BO (bounds_B) touches what is under it: its samples with an obstacle at most `reach` below,
// and the samples of obstacle parts at most `reach` under it (points in B).
absl::StatusOr<std::vector<Eigen::Vector3d>> SupportPoints(
    const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O, const Eigen::Isometry3d& X_BO,
    const Eigen::AlignedBox3d& bounds_B, const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts,
    double reach);

// The point of the support polygon (the convex hull of the support points seen from above) nearest to p_xy, and
// whether p_xy lies inside it (within `margin`). A single point or a line of support points has no inside.
struct SupportTest {
  bool inside = false;
  Eigen::Vector2d nearest = Eigen::Vector2d::Zero();
  double pivot_z = 0.0;  // height of the support point nearest to `nearest`
};
// The support test of p_xy (x, y in B, metres) against support_B (points in B, at least one).
SupportTest TestSupport(const std::vector<Eigen::Vector3d>& support_B, const Eigen::Vector2d& p_xy, double margin);

}  // namespace binpick
