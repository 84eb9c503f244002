#include "engine/grasp/grasp_pose_collision.h"

#include "absl/strings/str_cat.h"
#include "engine/grasp/suction_seal.h"

namespace binpick {

SuctionFacePlane SuctionFacePlaneAt(const Eigen::Isometry3d& X_WG, double above_plane_free_m) {
  const Eigen::Vector3d n_W = X_WG.linear().col(2);
  SuctionFacePlane plane;
  plane.normal_W = n_W.cast<float>();
  plane.offset_W = static_cast<float>(n_W.dot(X_WG.translation()) - above_plane_free_m);
  return plane;
}

GraspPoseTestResult TestGraspPose(const GraspPoseCandidate& c, const GraspPlanningScene& scene,
                                  const GraspPlannerInput& input, const GraspPlannerParams& params) {
  GraspPoseTestResult result;
  CloudRayTestOptions options;
  options.culling = params.culling;
  options.measure_clearance = params.measure_clearance;
  options.picked_instance = c.key.instance;
  if (input.suction_lip_radius_m > 0.0) {
    const Eigen::Isometry3d X_WG = c.X_WT * input.X_GT.inverse();
    const SuctionSealResult seal =
        TestSuctionSeal(scene.cloud, X_WG, c.key.instance, input.suction_lip_radius_m, params.seal);
    if (!seal.seals) {
      result.rejection = CandidateRejection{
          GraspRejection::kNoSeal, absl::StrCat("the lip does not seal: ", seal.sectors_supported, " of ",
                                                params.seal.sectors, " sectors on the face, ", seal.leaks, " of ",
                                                seal.points, " points off it")};
      return result;
    }
    const SuctionFacePlane plane = SuctionFacePlaneAt(X_WG, params.seal.above_plane_free_m);
    options.ignore_beyond_plane = true;
    options.plane_normal_W = plane.normal_W;
    options.plane_offset_W = plane.offset_W;
  }
  if (scene.bin != nullptr && scene.bin->Intersects(*input.gripper_T, c.X_WT)) {
    result.rejection = CandidateRejection{GraspRejection::kBinCollision, "the gripper intersects the bin"};
    return result;
  }
  result.ray = TestBodyAgainstCloud(*input.gripper_T, scene.cloud, c.X_WT, options);
  if (result.ray.collides()) {
    // The test stops at the first ray that hits, so no count is given.
    result.rejection = CandidateRejection{
        GraspRejection::kCloudCollision,
        "the cloud reaches into the gripper (a point's ray, through the occupied or unknown space behind it, hits it)"};
  }
  return result;
}

}  // namespace binpick
