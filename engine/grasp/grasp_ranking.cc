#include "engine/grasp/grasp_ranking.h"

#include <algorithm>
#include <cmath>

namespace binpick {

double WristYaw(const Eigen::Matrix3d& R_W_reference, const Eigen::Isometry3d& X_WT) {
  const Eigen::Matrix3d R_ref_T = R_W_reference.transpose() * X_WT.rotation();
  return std::atan2(R_ref_T(1, 0), R_ref_T(0, 0));
}

double GraspScore(const PlannedGrasp& grasp, double instance_score, int priority, double height_min_m,
                  double height_max_m, const GraspPlannerParams& params) {
  const double height_rel =
      height_max_m > height_min_m ? (grasp.height_m - height_min_m) / (height_max_m - height_min_m) : 0.5;
  const double tilt_rel = params.max_tilt_rad > 0.0 ? 1.0 - grasp.tilt_rad / params.max_tilt_rad : 1.0;
  const double clearance_rel = std::min(grasp.clearance_m, params.clearance_cap_m) / params.clearance_cap_m;
  return params.confidence_weight * instance_score + params.height_weight * height_rel +
         params.tilt_weight * tilt_rel + params.clearance_weight * clearance_rel +
         params.ranking.priority_weight * priority -
         params.ranking.wrist_weight_per_rad * std::abs(grasp.wrist_yaw_rad);
}

BestGraspPerSlot::BestGraspPerSlot(int num_instances, int num_grasp_points)
    : best_(num_instances, std::vector<std::optional<PlannedGrasp>>(num_grasp_points)) {}

void BestGraspPerSlot::Offer(const PlannedGrasp& grasp) {
  std::optional<PlannedGrasp>& slot = best_[grasp.key.instance][grasp.key.grasp_point];
  if (!slot.has_value() || grasp.score > slot->score + 1e-12) slot = grasp;
}

std::vector<PlannedGrasp> BestGraspPerSlot::Ranked() const {
  std::vector<PlannedGrasp> grasps;
  for (const auto& per_instance : best_) {
    for (const auto& slot : per_instance) {
      if (slot.has_value()) grasps.push_back(*slot);
    }
  }
  std::stable_sort(grasps.begin(), grasps.end(), [](const PlannedGrasp& a, const PlannedGrasp& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.key.instance != b.key.instance) return a.key.instance < b.key.instance;
    return a.key.grasp_point < b.key.grasp_point;
  });
  return grasps;
}

}  // namespace binpick
