#include "engine/grasp/grasp_removal.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/grasp/grasp_pose_collision.h"

namespace binpick {

std::optional<CandidateRejection> RemovalRejection(const RemovalSimulationResult& removal) {
  using Failure = RemovalSimulationResult::Failure;
  if (removal.failure == Failure::kApproachCloud || removal.failure == Failure::kApproachBin) {
    return CandidateRejection{
        GraspRejection::kApproachPath,
        absl::StrCat(removal.failure == Failure::kApproachBin ? "bin" : "cloud", " blocks the approach ",
                     std::round(removal.failed_at_m * 1e3), " mm after the pre-grasp pose")};
  }
  if (!removal.clear()) {
    return CandidateRejection{GraspRejection::kRetreatPath,
                              absl::StrCat(removal.failure == Failure::kRetreatBin ? "bin" : "cloud",
                                           " blocks the retreat at ", std::round(removal.failed_at_m * 1e3), " mm")};
  }
  return std::nullopt;
}

GraspRemovalTestResult TestGraspRemoval(const GraspPoseCandidate& c, const Eigen::Isometry3d& X_WO,
                                        const GraspPlanningScene& scene, const GraspPlannerInput& input,
                                        const GraspPlannerParams& params) {
  RemovalScene removal_scene;
  removal_scene.gripper_T = input.gripper_T;
  removal_scene.held_part_O = &scene.held_part_O;
  removal_scene.cloud = &scene.cloud;
  removal_scene.bin = scene.bin.get();
  removal_scene.up_W = -input.down_W;
  removal_scene.culling = params.culling;
  if (input.suction_lip_radius_m > 0.0) {
    const SuctionFacePlane plane =
        SuctionFacePlaneAt(c.X_WT * input.X_GT.inverse(), params.seal.above_plane_free_m);
    removal_scene.gripper_ignores_beyond_plane = true;
    removal_scene.plane_normal_W = plane.normal_W;
    removal_scene.plane_offset_W = plane.offset_W;
  }
  GraspRemovalTestResult result;
  result.removal = SimulateRemoval(removal_scene, c.X_WT, X_WO, c.key.instance, params.removal);
  result.rejection = RemovalRejection(result.removal);
  return result;
}

}  // namespace binpick
