#pragma once
// SurfaceReconstruction: a closed triangle surface through a merged teach cloud (points with outward normals), by
// Poisson reconstruction (PCL Poisson, Kazhdan et al. 2006; one thread, so the same cloud gives the same mesh), for
// visibility prediction and gripper collision; and its fidelity: the distance of the cloud's points to the surface,
// measured along each point's normal (Embree rays both ways, capped at max_probe_m). Where the cloud has no points
// (sides never seen) the surface is Poisson's smooth closure, which the fidelity does not measure (see
// TeachCoverage). Stateless free functions; thread-safe.

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

struct SurfaceReconstructionParams {
  int depth = 8;              // octree depth: 2^depth cells across 1.1 x the cloud's extent
  float samples_per_node = 1.5f;
  float point_weight = 4.0f;  // screening: pull of the points against the smooth fill
  double max_probe_m = 0.01;  // fidelity probes along the normal reach this far (farther counts as this)
  // Poisson closes unseen sides with a smooth balloon larger than the part; triangles farther than this from every
  // scan point are removed (0 = keep the closed surface).
  double trim_distance_m = 0.004;
};

struct SurfaceFidelity {
  double median_m = 0.0, p95_m = 0.0, max_m = 0.0;  // distance of the cloud's points to the surface
  int64_t points = 0;
  int64_t beyond_probe = 0;  // points with no surface within max_probe_m along their normal
};

// The surface of cloud_O (O, metres, unit outward normals), outward counter-clockwise triangles, in O.
// InvalidArgument for fewer than 100 points or no normals; Internal when the reconstruction gives no triangles.
absl::StatusOr<TriangleMesh> ReconstructSurface(const PointCloud& cloud_O, const SurfaceReconstructionParams& params);

// The triangles of mesh_O whose centre lies within max_distance_m of a point of cloud_O (vertices compacted): the
// surface where the scans saw the part, open where they did not. *trimmed_area_share gets the share of the surface
// area removed.
TriangleMesh TrimToSeenSurface(const TriangleMesh& mesh_O, const PointCloud& cloud_O, double max_distance_m,
                               double* trimmed_area_share);

// Distances of cloud_O's points to mesh_O along their normals.
absl::StatusOr<SurfaceFidelity> MeasureSurfaceFidelity(const PointCloud& cloud_O, const TriangleMesh& mesh_O,
                                                       double max_probe_m);

}  // namespace binpick
