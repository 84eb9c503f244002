#pragma once
// Grasp planner (seed 000, section V, gripping point determination): for every accepted part instance (best
// recognition score first) and every grasp point of its part, every symmetric variant of the TCP pose
// X_WT = X_WO * X_OG * X_GT is
//   1. checked for confidence (LOW_CONFIDENCE) and approach tilt from world vertical (TILT); for a suction cup
//      (GraspPlannerInput::suction_lip_radius_m > 0) the observed surface under the lip must seal (NO_SEAL, below),
//   2. tested against the cloud with the ray test (CLOUD_COLLISION) and against the bin mesh (BIN_COLLISION); a
//      suction cup's tests ignore the points beyond the face plane it lands on (SuctionSealParams::
//      above_plane_free_m): it stays above that face, only its margin and press reach beyond,
//   3. removal-simulated: approach from the pre-grasp pose and retreat with the held part (APPROACH_PATH,
//      RETREAT_PATH),
// and the surviving grasps are ranked by the score below. The best variant of each (instance, grasp point) is
// returned; every rejected variant is reported with its reason.
//
// Score (higher is better; each term in [0, 1] times its weight, defaults in GraspPlannerParams):
//   confidence_weight * instance score
// + height_weight     * (height of G along up_W - lowest) / (highest - lowest), over the planned candidates
// + tilt_weight       * (1 - tilt / max_tilt)            (1 when max_tilt is 0)
// + clearance_weight  * min(clearance, clearance_cap) / clearance_cap   (clearance: CloudRayTestResult)
// + priority_weight   * grasp point priority
// - wrist_weight_per_rad * |wrist yaw from GraspRankingParams::R_W_reference|
//
// Suction seal: see suction_seal.h.
//
// Frames: W is the world of the cell; a request without a cell passes the cloud in S, p_WS = 0 and
// down_W = +Z (the sensor's viewing axis), and gets its grasps in S. Units SI.
// Free function; thread-safe (inputs are read only); deterministic.

#include "absl/status/statusor.h"
#include "engine/grasp/grasp_plan.h"

namespace binpick {

// InvalidArgument for missing inputs, a part without grasp points, non-finite poses or a bad down_W / params;
// DeadlineExceeded when params.deadline passes.
absl::StatusOr<GraspPlan> PlanGrasps(const GraspPlannerInput& input, const GraspPlannerParams& params = {});

}  // namespace binpick
