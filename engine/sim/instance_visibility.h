#pragma once
// How much of each rendered instance the sensor sees: first-hit pixels in the label image of RenderBinDepth over the
// pixels the instance would cover alone (no bin, no other parts). Frames W world, S sensor, O part. Free function;
// thread-safe; deterministic.

#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// The visibility of one instance.
struct InstanceVisibility {
  int visible_pixels = 0;         // pixels where this instance is the first hit (before noise and dropouts)
  int silhouette_pixels = 0;      // pixels it would cover alone in the image
  double visible_fraction = 0.0;  // visible_pixels / silhouette_pixels (0 when it is outside the image)
};

// The visibility of the instances of part_mesh_O at X_WO_instances (W) in `labels` (CV_32SC1, camera's size, the
// index of the instance first hit per pixel, negative for none), seen by `camera` at X_WS. The silhouette is ray
// cast only inside the projection of the instance's bounding box (the whole image when a corner is behind the
// sensor), against a scene holding that instance alone. One entry per instance, in order.
absl::StatusOr<std::vector<InstanceVisibility>> MeasureInstanceVisibility(
    const TriangleMesh& part_mesh_O, const std::vector<Eigen::Isometry3d>& X_WO_instances, const cv::Mat& labels,
    const PinholeCamera& camera, const Eigen::Isometry3d& X_WS);

}  // namespace binpick
