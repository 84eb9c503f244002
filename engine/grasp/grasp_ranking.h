#pragma once
// Stage 5 of the grasp planner: ranking. Each accepted candidate is scored (the score of grasp_planner.h's
// comment); the best variant of each (instance, grasp point) is kept, and the kept grasps are ranked best score
// first (ties: lower instance, then lower grasp point index). Deterministic; BestGraspPerSlot is not thread-safe.

#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "engine/grasp/grasp_plan.h"

namespace binpick {

// Rotation of the TCP about its approach axis from R_W_reference (atan2 of R_ref_T's first column), radians.
double WristYaw(const Eigen::Matrix3d& R_W_reference, const Eigen::Isometry3d& X_WT);

// The score of `grasp` (its height_m, tilt_rad, clearance_m and wrist_yaw_rad set) of an instance with recognition
// score instance_score and a grasp point of `priority`; heights normalised over [height_min_m, height_max_m]
// (0.5 when the range is empty).
double GraspScore(const PlannedGrasp& grasp, double instance_score, int priority, double height_min_m,
                  double height_max_m, const GraspPlannerParams& params);

// The best-scoring grasp of every (instance, grasp point).
class BestGraspPerSlot {
 public:
  // Empty slots for num_instances x num_grasp_points.
  BestGraspPerSlot(int num_instances, int num_grasp_points);
  // Keeps `grasp` when its slot is empty or it beats the kept one by more than 1e-12.
  void Offer(const PlannedGrasp& grasp);
  // The kept grasps, best first (ties: lower instance, then grasp point).
  std::vector<PlannedGrasp> Ranked() const;

 private:
  std::vector<std::vector<std::optional<PlannedGrasp>>> best_;  // [instance][grasp point]
};

}  // namespace binpick
