#pragma once
// The contact search of the synthetic bin, shared by the drop and by settling: how far a part can move straight
// down before it touches the bin or another part (ray casts both ways from dense surface samples), and whether a
// pose makes two parts' sampled surfaces enter each other (point-in-mesh tests). Everything in the bin frame B
// (+Z up); parts are instances of one mesh O. Free functions; thread-safe (the scenes are only read).

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "engine/mesh/embree_scene.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// A part placed in the bin: its pose X_BO and its mesh's bounding box in B at that pose.
struct PlacedPart {
  Eigen::Isometry3d X_BO;
  Eigen::AlignedBox3d bounds_B;
};

// A placed part as an obstacle of the contact search: the part (not owned) and its geometry id in the obstacle
// scene.
struct Obstacle {
  const PlacedPart* part;
  int32_t geometry_id;
};

// Bounding box in B of mesh_O's vertices posed at X_BO.
Eigen::AlignedBox3d TransformedBounds(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_BO);

// The contact-search samples of a part (in O): all vertices, points along every edge and area-weighted points
// inside the triangles (at most 20000), about 1/50 of the bounding diagonal apart. The same mesh always gives the
// same samples (fixed seed); the drop and settling use the same ones.
std::vector<Eigen::Vector3d> ContactSamples(const TriangleMesh& part_mesh_O);

// The vertical rays of the contact search of the part at X_BO (bounds_B), each reach_m long (infinity: unbounded):
// down (-Z_B) from its samples against `obstacles` (the bin and other parts, in B), then up (+Z_B) from the samples
// of the obstacle parts under it (overlapping it in x and y, bottom below its top, top no lower than reach_m under
// its bottom) against the part alone. Calls on_hit(origin_B, distance) for every hit, in that order.
absl::Status CastVerticalContactRays(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                     const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                     const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts,
                                     double reach_m,
                                     const std::function<void(const Eigen::Vector3f& origin_B, float distance)>& on_hit);

// How far the part at X_BO (bounds_B) can move straight down (-Z_B) before it touches the obstacles: downward rays
// from its surface samples against `obstacles` (the bin and other parts, in B), and upward rays from the samples
// of the obstacle parts under it against the moving part. Infinity when nothing lies below.
absl::StatusOr<double> DropDistance(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                    const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                    const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts);

// Conservative check of the sampled surfaces (edge-edge contacts the rays can miss): true when a sample of the part
// at X_BO lies inside an obstacle part or a sample of an obstacle part lies inside it. The bin is not tested: the
// callers keep the part's bounds inside the walls and above the floor.
absl::StatusOr<bool> Penetrates(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts);

}  // namespace binpick
