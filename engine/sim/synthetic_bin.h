#pragma once
// Synthetic bin-picking scenes with ground truth: N instances of one part mesh dropped into an open box (the bin),
// non-penetrating and piled (bin_drop.h), then a depth image rendered from a pinhole sensor above the bin by ray
// casting with Embree, with sensor-like noise (bin_depth_render.h), and how much of each instance is visible
// (instance_visibility.h). Frames: W world; B bin (origin at the centre of the inner floor, +Z up, walls along +-X
// and +-Y), placed at X_WB; S sensor (PinholeCamera convention: +Z viewing); O part (the mesh's frame). Units SI
// (metres, radians). Free functions; thread-safe; deterministic for a given seed (bit-identical output).

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/cloud/point_cloud.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/bin_depth_render.h"
#include "engine/sim/synthetic_bin_params.h"

namespace binpick {

// One dropped part.
struct SyntheticInstance {
  Eigen::Isometry3d X_WO;
  Eigen::Isometry3d X_SO;
  int visible_pixels = 0;     // pixels where this instance is the first hit (before noise and dropouts)
  int silhouette_pixels = 0;  // pixels it would cover alone in the image (no bin, no other parts)
  double visible_fraction = 0.0;  // visible_pixels / silhouette_pixels (0 when it is outside the image)
};

// A rendered bin scene with its ground truth; owns everything it holds.
struct SyntheticBinScene {
  cv::Mat depth_m;                   // CV_32FC1, camera.height_px x camera.width_px, Z in S (metres), 0 = no return
  cv::Mat instance_id;               // CV_32SC1, same size: index into instances of the first hit (before noise),
                                     // kBinLabel for the bin, kNoHitLabel for nothing
  PinholeCamera camera;
  Eigen::Isometry3d X_WS;
  Eigen::Isometry3d X_WB;
  std::vector<SyntheticInstance> instances;  // in drop order (later ones tend to lie on top)
  int requested_instances = 0;       // params.num_instances; instances.size() may be smaller if the bin is full
  TriangleMesh bin_mesh_W;           // walls + floor, closed boxes, in W
  double drop_s = 0.0, render_s = 0.0;  // wall-clock seconds

  static constexpr int32_t kBinLabel = kRenderedBinLabel;
  static constexpr int32_t kNoHitLabel = kRenderedNoHitLabel;
};

// Default sensor pose: `height_m` above the inner floor centre of the bin at X_WB, looking down along -Z_B.
Eigen::Isometry3d DefaultBinSensorPose(const Eigen::Isometry3d& X_WB, double height_m = 1.0);

// Drops the part (mesh_O in metres, closed mesh) and renders the scene. InvalidArgument for an empty or non-finite
// mesh, a part whose bounding sphere does not fit the bin, bad sizes, counts, noise or camera parameters, or a
// sensor that is not above the bin floor.
absl::StatusOr<SyntheticBinScene> MakeSyntheticBinScene(const TriangleMesh& part_mesh_O,
                                                        const SyntheticBinParams& params);

// The rendered depth as an organized cloud in S (NaN where there is no return).
absl::StatusOr<PointCloud> SyntheticSceneCloud_S(const SyntheticBinScene& scene);

}  // namespace binpick
