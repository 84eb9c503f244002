#include "engine/recognition3d/pose_refinement.h"

#include <algorithm>

#include "engine/common/stopwatch.h"

namespace binpick {
namespace {

// Grid cell for the correspondence search: the largest ICP distance (metres), at least 0.1 mm.
float GridCell(const PartModel& model, const IcpParams& params) {
  double max_icp_rel = 0.0;
  for (const double r : params.max_distance_rel) max_icp_rel = std::max(max_icp_rel, r);
  return static_cast<float>(std::max(max_icp_rel * model.diameter_m(), 1e-4));
}

}  // namespace

PoseRefinement::PoseRefinement(const PartModel& model, const PointCloud& scene_S, const IcpParams& params,
                               const RoiContainment& roi)
    : model_(model), scene_S_(scene_S), params_(params), roi_(roi),
      grid_S_(&scene_S.points, GridCell(model, params)) {}

std::optional<IcpResult> PoseRefinement::Refine(const Eigen::Isometry3d& X_SO_init, DetectionResult* result) const {
  const StageClock::time_point t = StageClock::now();
  const Eigen::Vector3f viewpoint_S = Eigen::Vector3f::Zero();  // the sensor is the origin of S
  IcpResult icp = RefinePointToPlane(model_, X_SO_init, scene_S_, grid_S_, viewpoint_S, params_);
  result->refine_s += SecondsSince(t);
  if (!icp.ok) {
    ++result->rejected_by_test;
    return std::nullopt;
  }
  if (!roi_.ContainsRefined(icp.X_SO)) {
    ++result->rejected_by_roi;
    return std::nullopt;
  }
  return icp;
}

}  // namespace binpick
