#pragma once
// ScanSegmentation: the part's points in one teach scan. A teach scan shows the part alone on a flat support (a
// table, an empty bin floor), seen from a sensor S. The scan is voxel-subsampled and given normals toward the
// sensor (PrepareScene), its support planes (EstimateSupportPlanes_S, RANSAC) and everything within a clearance of
// them or behind them are removed, the rest (optionally cropped to a box in S) is split into Euclidean clusters
// (flood fill over a PointGrid), and the largest cluster is the part, with the clusters that come within 1.5 gaps
// of it (pieces of a sparse scan). A second cluster of comparable size farther away means two objects (InvalidArgument: the teach step cannot tell which one is the part). Stateless free function;
// thread-safe; deterministic.

#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/cloud/support_planes.h"

namespace binpick {

struct ScanSegmentationParams {
  double voxel_m = 0.0015;            // subsampling of the scan (and the spacing of the taught model's points)
  double plane_clearance_m = 0.002;   // points this close to a support plane (or behind it) are the support
  // Points closer than the gap belong to one cluster: cluster_gap_m, or gap_per_spacing times the median spacing
  // of the prepared points when that is larger (a sparse scan).
  double cluster_gap_m = 0.005;
  double gap_per_spacing = 3.0;
  int min_part_points = 150;          // the part's cluster must have at least this many points
  // A second cluster with at least this share of the largest one's points (and min_part_points) is a second
  // object: the scan is refused.
  double second_object_share = 0.25;
  // Clusters that come within attach_gaps times the cluster gap of the largest are pieces of the part, kept with
  // it: a sparse scan or model file splits at its thin places (the opencv-doc parasaurolophus lost 16 % of its
  // points that way); a second object put apart on the support, as teaching asks, lies farther.
  double attach_gaps = 1.5;
  // ... when they hold at least this share of its points: smaller specks near the part are the sensor's mixed
  // pixels at its edges (kept, they cost the elbow's surface its fidelity: p95 1.0 -> 10 mm).
  double attach_min_share = 0.02;
  // A cloud whose own normals face its sensor less often than this is not one view (a model file, a merged scan):
  // its normals' orientation is kept (PrepareScene would turn them all toward the origin of S).
  double single_view_facing_share = 0.9;
  std::optional<Eigen::AlignedBox3d> box_S;  // keep only points inside this box (S, metres); unset = everywhere
  // The support: only the floor by default (max_planes 1); an upright flat face of a long part must not pass for a
  // bin wall.
  SupportPlaneParams support = [] {
    SupportPlaneParams p;
    p.max_planes = 1;
    return p;
  }();
};

// What segmentation found in one scan; part_S holds the part's points (S, metres) with unit normals toward the
// sensor.
struct SegmentedScan {
  PointCloud part_S;
  // What the sensor saw along its rays, for ScanAlignment's free-space check (a pose may neither put the part where
  // the scan saw through to the table nor below the table's plane): the prepared points off the support (the part
  // and anything else) and the support's points (S).
  PointCloud seen_S, support_S;
  // The support the part rests on (S, normal toward the sensor, signedDistance > 0 on the part's side); unset when
  // none was found (a model file, a merged scan).
  std::optional<Eigen::Hyperplane<double, 3>> support_plane_S;
  int64_t input_points = 0;       // finite points of the scan
  int64_t prepared_points = 0;    // after voxel subsampling, with a normal
  int64_t support_points = 0;     // removed as the support (planes)
  int support_planes = 0;
  int clusters = 0;               // clusters with at least min_part_points
  int64_t second_cluster_points = 0;  // the largest cluster not kept with the part (0: none)
  int attached_clusters = 0;          // clusters kept with the largest (within attach_gaps gaps of it) ...
  int64_t attached_points = 0;        // ... and their points
  bool own_normals = false;       // the cloud's own normal orientation was kept (not one view)
};

// Segments the part in cloud_S (metres, S, the sensor at the origin; organized or not, normals optional).
// `what` names the scan in error messages ("scan 2 (b.ply)"). InvalidArgument for an empty scan, a scan with no
// part left once the support is removed, or two objects.
absl::StatusOr<SegmentedScan> SegmentPartInScan(const PointCloud& cloud_S, const ScanSegmentationParams& params,
                                                const std::string& what);

}  // namespace binpick
