#pragma once
// Stage 4 of the grasp planner: the removal. From the pre-grasp pose the gripper approaches the grasp, then lifts
// with the held part (SimulateRemoval, removal_simulation.h); a collision on the way in is APPROACH_PATH, on the
// way out RETREAT_PATH (cloud or bin, said in the detail). A suction cup's gripper tests ignore the points beyond
// the face it lands on, as at the grasp pose (grasp_pose_collision.h). Free functions; thread-safe; deterministic.

#include <optional>

#include <Eigen/Geometry>

#include "engine/grasp/grasp_candidate_set.h"
#include "engine/grasp/grasp_filters.h"
#include "engine/grasp/grasp_plan.h"
#include "engine/grasp/grasp_planning_scene.h"
#include "engine/grasp/removal_simulation.h"

namespace binpick {

struct GraspRemovalTestResult {
  std::optional<CandidateRejection> rejection;  // nullopt: both paths are clear
  RemovalSimulationResult removal;
};

// The rejection for a failed removal (nullopt when it is clear).
std::optional<CandidateRejection> RemovalRejection(const RemovalSimulationResult& removal);

// Simulates the removal of candidate c of the instance posed at X_WO.
GraspRemovalTestResult TestGraspRemoval(const GraspPoseCandidate& c, const Eigen::Isometry3d& X_WO,
                                        const GraspPlanningScene& scene, const GraspPlannerInput& input,
                                        const GraspPlannerParams& params);

}  // namespace binpick
