#pragma once
// PoseRefinement: the detector's refinement stage. A cluster's pose is refined by point-to-plane ICP against the
// prepared scene (RefinePointToPlane, on a PointGrid built once per scene with cells of the largest correspondence
// distance) and must then lie in the search box (RoiContainment::ContainsRefined).
// Ownership: keeps references to the model, the scene, the ICP params and the containment (all must outlive it).
// Thread-safety: immutable after construction; Refine may run concurrently (with one result per thread).

#include <optional>

#include <Eigen/Geometry>

#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/point_grid.h"
#include "engine/recognition3d/roi_containment.h"

namespace binpick {

class PoseRefinement {
 public:
  // scene_S: prepared points (metres, S, sensor at the origin) with normals toward the sensor.
  PoseRefinement(const PartModel& model, const PointCloud& scene_S, const IcpParams& params,
                 const RoiContainment& roi);

  // Refines X_SO_init (part O in S). The refined result, or nullopt when ICP found too few correspondences
  // (counted in result->rejected_by_test) or the refined pose leaves the search box (result->rejected_by_roi).
  // Adds the ICP time to result->refine_s.
  std::optional<IcpResult> Refine(const Eigen::Isometry3d& X_SO_init, DetectionResult* result) const;

 private:
  const PartModel& model_;
  const PointCloud& scene_S_;
  const IcpParams& params_;
  const RoiContainment& roi_;
  PointGrid grid_S_;
};

}  // namespace binpick
