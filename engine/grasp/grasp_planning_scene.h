#pragma once
// What the grasp planner tests against, prepared once per PlanGrasps call: the ray cloud (rays, angular index,
// hole filling) with the points each instance explains or would take along, the bin as an Embree scene and the
// held part's collision model (the part mesh inflated by held_part_margin_m, in O). Owns everything; const use is
// thread-safe.

#include <memory>

#include "absl/status/statusor.h"
#include "engine/common/stopwatch.h"
#include "engine/grasp/cloud_ray_collision.h"
#include "engine/grasp/grasp_plan.h"
#include "engine/grasp/gripper_collision_model.h"
#include "engine/grasp/removal_simulation.h"

namespace binpick {

struct GraspPlanningScene {
  RayCloud cloud;                           // in W, labelled with the instances (their index in the input)
  std::unique_ptr<BinCollisionScene> bin;   // null when the input has no bin mesh
  GripperCollisionModel held_part_O;        // the picked part, for the retreat
};

// Builds the scene of a validated input; records filled_points and the prepare_* timings (since `start`) in
// `stats`. Errors of the ray cloud, the labels or the bin pass through; a bad part mesh is InvalidArgument.
absl::StatusOr<GraspPlanningScene> PrepareGraspPlanningScene(const GraspPlannerInput& input,
                                                             const GraspPlannerParams& params,
                                                             StageClock::time_point start, GraspPlanStats* stats);

}  // namespace binpick
