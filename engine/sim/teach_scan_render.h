#pragma once
// Synthetic teach scans: a part resting on a table (a large flat box, top face z_W = 0) seen by a pinhole sensor
// from a chosen direction, rendered with the bin renderer's noise model (RenderBinDepth) into an organized cloud in
// S, with the ground truth X_WO and X_WS. For teaching tests and binpick-eval-teach (the CAD is only used here, to
// render; the teach step sees the cloud). Frames W (table top at z = 0, +Z up), S sensor, O part. Free functions;
// thread-safe; deterministic for a given seed.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/cloud/point_cloud.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/synthetic_bin_params.h"

namespace binpick {

// The pose of the part turned by R_WO and lowered onto the table: its lowest vertex at z_W = gap_m, its bounding
// box centred over (x, y) = (0, 0).
Eigen::Isometry3d RestOnTable(const TriangleMesh& mesh_O, const Eigen::Matrix3d& R_WO, double gap_m = 0.0005);

// A sensor at distance_m from the world origin, elevation_rad above the table, azimuth_rad about +Z_W, looking at
// the origin (S +Z toward it).
Eigen::Isometry3d LookAtOrigin(double distance_m, double elevation_rad, double azimuth_rad);

// Renders the part at each of X_WO_instances (none: the table alone) on the table (1 x 1 m) as `camera` at X_WS
// sees it, with `noise`'s depth noise and dropouts drawn from `seed`: an organized cloud in S (metres, NaN where
// there is no return).
absl::StatusOr<PointCloud> RenderTeachScan(const TriangleMesh& mesh_O, const std::vector<Eigen::Isometry3d>& X_WO_instances,
                                                const Eigen::Isometry3d& X_WS, const PinholeCamera& camera,
                                                const SyntheticBinParams& noise, uint32_t seed);

// One synthetic teach scan: the part's orientation on the table and the sensor's direction (at distance_m).
struct TeachScanView {
  Eigen::Matrix3d R_WO = Eigen::Matrix3d::Identity();
  double elevation_rad = 1.0;
  double azimuth_rad = 0.0;
};

// The scans of `views` (scan k with noise seed seed + k) with their ground truth: scan k's cloud in its S_k, the
// sensor pose X_WS[k] and the part's pose X_WO[k] (RestOnTable of the view's orientation).
struct SyntheticTeachScans {
  std::vector<PointCloud> clouds_S;
  std::vector<Eigen::Isometry3d> X_WS, X_WO;
};
absl::StatusOr<SyntheticTeachScans> RenderTeachScans(const TriangleMesh& mesh_O, const std::vector<TeachScanView>& views,
                                                     const PinholeCamera& camera, const SyntheticBinParams& noise,
                                                     uint32_t seed, double distance_m = 0.5);

}  // namespace binpick
