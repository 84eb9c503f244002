#pragma once
// Stage 3 of the grasp planner: the tests at the grasp pose X_WT, in order:
//   - a suction cup's seal (NO_SEAL, suction_seal.h);
//   - the known bin (BIN_COLLISION), before the cloud: a tilted approach swings the wrist into a wall, whose points
//     the cloud shows too; the bin names the cause;
//   - the cloud ray test (CLOUD_COLLISION, cloud_ray_collision.h): what the bin model does not know (parts, unknown
//     space). The picked instance's own points inside the gripper's contact zones do not count.
// A suction cup rests on the face (G's x-y plane): what lies beyond it (a flush neighbour beside the lip, the
// margin and the press below the lip) is not a collision of the cup; the seal test owns the lip's footprint.
// Free functions; thread-safe (the scene is read only); deterministic.

#include <optional>

#include <Eigen/Geometry>

#include "engine/grasp/cloud_ray_collision.h"
#include "engine/grasp/grasp_candidate_set.h"
#include "engine/grasp/grasp_filters.h"
#include "engine/grasp/grasp_plan.h"
#include "engine/grasp/grasp_planning_scene.h"

namespace binpick {

// The plane {p : normal_W . p = offset_W} beyond which (normal_W . p_W > offset_W) a suction cup's collision
// tests ignore the points (CloudRayTestOptions::ignore_beyond_plane).
struct SuctionFacePlane {
  Eigen::Vector3f normal_W = Eigen::Vector3f::UnitZ();  // +Z_G: into the part
  float offset_W = 0.0f;                                // metres
};

// The face plane of the grasp frame X_WG (G's x-y plane), shifted above_plane_free_m out of the part.
SuctionFacePlane SuctionFacePlaneAt(const Eigen::Isometry3d& X_WG, double above_plane_free_m);

struct GraspPoseTestResult {
  std::optional<CandidateRejection> rejection;  // nullopt: the pose is clear
  CloudRayTestResult ray;                       // of the cloud test (all counts 0 when it did not run)
};

// The tests at candidate c's pose (gripper input.gripper_T, grasp frame X_WG = X_WT * X_GT^-1).
GraspPoseTestResult TestGraspPose(const GraspPoseCandidate& c, const GraspPlanningScene& scene,
                                  const GraspPlannerInput& input, const GraspPlannerParams& params);

}  // namespace binpick
