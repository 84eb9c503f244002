#pragma once
// Scene preparation for 3D recognition: crop a sensor cloud to a box in world or sensor coordinates (the bin / ROI),
// voxel-subsample it and give every point a unit normal oriented toward the sensor. Organized clouds (from a depth
// image) get a PCA normal per kept point from its pixel neighbourhood (radius-gated in 3D), or on request
// integral-image normals (PCL IntegralImageNormalEstimation) on the full image before cropping; unorganized clouds
// of scanner density get the same PCA normal from a voxel window (the points within the radius in 3D, found on a
// voxel grid), the densest the PCA of each voxel's own points, sparse ones k-nearest-neighbour PCA normals (PCL
// NormalEstimationOMP); clouds that already carry normals keep them (only re-oriented). Each stage reports counts and wall-clock timings. Stateless free function; thread-safe;
// deterministic (same input and params -> same output, bit for bit, for any num_threads).

#include <cstdint>
#include <optional>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"

namespace binpick {

enum class NormalMethod {
  kAuto = 0,           // organized input: pixel-window PCA; unorganized: keep file normals, else by density a
                       // voxel window, each voxel's own points or k neighbours
  kIntegralImage = 1,  // organized input only (InvalidArgument otherwise): PCL integral image on every pixel
  kKNeighbours = 2,    // always recompute by PCA over k neighbours
  // Organized input only: after voxel subsampling, one PCA normal per kept voxel from the pixels around the voxel's
  // most central point, within normal_radius_rel voxels in 3D (so neighbours across a depth jump, e.g. a part
  // lying on another, never mix in). Cost follows the kept points, not the image: about 20x faster than the
  // integral image on a 640x480 bin (tests/bench/scene_preparation_bench.cc) and as accurate.
  kPixelWindow = 3,
};

struct ScenePreparationParams {
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  // pose of the sensor in world
  std::optional<Eigen::AlignedBox3d> roi_W;                // crop box in W (metres, through X_WS); unset = no box
  std::optional<Eigen::AlignedBox3d> roi_S;                // crop box in S (metres); unset = no box. Both set: both
  double voxel_size_m = 0.0;                               // voxel edge for subsampling; 0 = no subsampling
  NormalMethod normal_method = NormalMethod::kAuto;
  int normal_k_neighbours = 12;                            // unorganized clouds
  // Unorganized clouds without normals, kAuto: when the median voxel holds at least this many points, each voxel's
  // normal is the PCA of its own points (dense scanners); sparser clouds use k neighbours among the voxels.
  int voxel_normal_min_points = 12;
  // Unorganized clouds without normals, kAuto: when the median voxel holds at least this many points (and fewer than
  // voxel_normal_min_points), the normals come from a voxel window, as an organized cloud's from its pixel window:
  // per voxel the PCA of the points within normal_radius_rel voxels of its most central point (a laser scanner's
  // cloud of a bin: 2-5 points per voxel; about 5x faster than k neighbours and as a depth image gets them,
  // docs/recognition-3d.md).
  int voxel_window_min_points = 2;
  // Integral-image normals (organized clouds): smoothing window (px) and the depth jump (relative to depth) above
  // which neighbours are not averaged across (object borders).
  float integral_smoothing_px = 10.0f;
  float integral_max_depth_change_factor = 0.02f;
  // Pixel-window normals (organized clouds): neighbourhood radius in voxel sizes (or in metres when voxel_size_m is
  // 0: normal_radius_m), and at least this many neighbours for a normal.
  double normal_radius_rel = 1.5;
  double normal_radius_m = 0.004;
  int normal_min_neighbours = 6;
  int num_threads = 1;                                     // for k-neighbour normals; 0 = all cores
};

struct PreparedScene {
  // Unorganized, finite points in S (metres) inside the ROI, subsampled, each with a finite unit normal n such
  // that n . (sensor origin - p) >= 0. Points whose normal could not be estimated are dropped.
  PointCloud cloud_S;
  int64_t input_points = 0;         // including NaN (organized) points
  int64_t finite_points = 0;
  int64_t after_crop = 0;
  int64_t after_subsampling = 0;
  int64_t dropped_without_normal = 0;
  int64_t normals_flipped = 0;      // normals turned around to face the sensor
  bool used_integral_image = false;
  double crop_s = 0.0, subsample_s = 0.0, normals_s = 0.0, total_s = 0.0;  // wall-clock seconds
};

// Runs crop -> subsample -> normals on cloud_S (organized clouds, kAuto / kPixelWindow: crop -> subsample -> a
// pixel-window normal per kept point; kIntegralImage: normals -> crop -> subsample, with normals averaged per voxel
// and renormalised). InvalidArgument for an empty cloud, a cloud without a finite point,
// non-finite params, negative voxel size, k < 3, an empty ROI box (roi_W or roi_S), or mismatched normals size.
absl::StatusOr<PreparedScene> PrepareScene(const PointCloud& cloud_S, const ScenePreparationParams& params);

}  // namespace binpick
