#include "engine/grasp/grasp_planner.h"

#include <cmath>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/common/stopwatch.h"
#include "engine/grasp/grasp_candidate_set.h"
#include "engine/grasp/grasp_filters.h"
#include "engine/grasp/grasp_planning_scene.h"
#include "engine/grasp/grasp_pose_collision.h"
#include "engine/grasp/grasp_ranking.h"
#include "engine/grasp/grasp_removal.h"

namespace binpick {
namespace {

// InvalidArgument for missing inputs, a part without grasp points, a bad suction set-up or non-finite poses.
absl::Status ValidateInput(const GraspPlannerInput& input, const GraspPlannerParams& params) {
  if (input.gripper_T == nullptr) return absl::InvalidArgumentError("PlanGrasps: no gripper collision model given");
  if (input.cloud_W == nullptr) return absl::InvalidArgumentError("PlanGrasps: no cloud given");
  if (input.part_mesh_O == nullptr || input.part_mesh_O->triangles.empty()) {
    return absl::InvalidArgumentError("PlanGrasps: no part mesh given; the part's mesh is needed for its points");
  }
  if (input.grasp_points.empty()) {
    return absl::InvalidArgumentError("PlanGrasps: the part has no grasp points; define at least one X_OG");
  }
  if (!std::isfinite(input.suction_lip_radius_m) || input.suction_lip_radius_m < 0.0 ||
      !(params.seal.inner_radius_fraction >= 0.0 && params.seal.inner_radius_fraction < 1.0) ||
      !(params.seal.flatness_m > 0.0) || params.seal.sectors < 1) {
    return absl::InvalidArgumentError(
        "PlanGrasps: suction_lip_radius_m must be >= 0, seal.inner_radius_fraction in [0, 1), seal.flatness_m > 0, "
        "seal.sectors >= 1");
  }
  if (!input.X_GT.matrix().allFinite() || !input.p_WS.allFinite()) {
    return absl::InvalidArgumentError("PlanGrasps: X_GT or the sensor origin p_WS is not finite");
  }
  if (!input.down_W.allFinite() || std::abs(input.down_W.norm() - 1.0) > 1e-6) {
    return absl::InvalidArgumentError("PlanGrasps: down_W must be a unit vector");
  }
  for (size_t g = 0; g < input.grasp_points.size(); ++g) {
    if (!input.grasp_points[g].X_OG.matrix().allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("PlanGrasps: grasp point ", g, " has a non-finite X_OG"));
    }
  }
  for (size_t i = 0; i < input.instances.size(); ++i) {
    if (!input.instances[i].X_WO.matrix().allFinite() || !std::isfinite(input.instances[i].score)) {
      return absl::InvalidArgumentError(absl::StrCat("PlanGrasps: instance ", i, " has a non-finite pose or score"));
    }
  }
  return absl::OkStatus();
}

// InvalidArgument for parameters out of range.
absl::Status ValidateParams(const GraspPlannerParams& params) {
  if (!(params.max_tilt_rad >= 0.0) || params.max_instances < 0 || !(params.clearance_cap_m > 0.0) ||
      !(params.removal.step_m > 0.0) || params.removal.approach_distance_m < 0.0 ||
      params.removal.retreat_distance_m < 0.0) {
    return absl::InvalidArgumentError(
        "PlanGrasps: max_tilt_rad, approach/retreat distances must be >= 0, step and clearance_cap > 0, "
        "max_instances >= 0");
  }
  return absl::OkStatus();
}

// Records a rejected candidate in the plan.
void Reject(const GraspPoseCandidate& c, CandidateRejection rejection, GraspPlan* plan) {
  plan->rejections.push_back({c.key, c.X_WT, rejection.reason, std::move(rejection.detail)});
  ++plan->stats.rejected_by_reason[static_cast<int>(rejection.reason)];
  ++plan->stats.rejected;
}

// Stages 2-4 for one candidate: the filters, the tests at the grasp pose and the removal. The accepted grasp
// (unscored), or nullopt after recording the rejection.
std::optional<PlannedGrasp> TestCandidate(const GraspPoseCandidate& c, int planned, bool deadline_passed,
                                          const GraspPlanningScene& scene, const GraspPlannerInput& input,
                                          const GraspPlannerParams& params, GraspPlan* plan) {
  const InstancePose& instance = input.instances[c.key.instance];
  const double tilt = ApproachTilt(c.X_WT, input.down_W);
  if (auto rejection = FilterCandidate(c.rank, planned, deadline_passed, instance.score, tilt, params)) {
    Reject(c, *std::move(rejection), plan);
    return std::nullopt;
  }
  StageClock::time_point t0 = StageClock::now();
  GraspPoseTestResult at_pose = TestGraspPose(c, scene, input, params);
  plan->stats.rays_cast += at_pose.ray.rays_cast;
  plan->stats.points_culled += at_pose.ray.points_culled;
  plan->stats.points_tested += at_pose.ray.points_total - at_pose.ray.points_culled - at_pose.ray.points_excluded;
  plan->stats.grasp_test_s += SecondsSince(t0);
  if (at_pose.rejection) {
    Reject(c, *std::move(at_pose.rejection), plan);
    return std::nullopt;
  }
  t0 = StageClock::now();
  GraspRemovalTestResult removal = TestGraspRemoval(c, instance.X_WO, scene, input, params);
  plan->stats.removal_s += SecondsSince(t0);
  plan->stats.rays_cast += removal.removal.rays_cast;
  plan->stats.points_culled += removal.removal.points_culled;
  if (removal.rejection) {
    Reject(c, *std::move(removal.rejection), plan);
    return std::nullopt;
  }
  PlannedGrasp grasp;
  grasp.key = c.key;
  grasp.X_WT = c.X_WT;
  grasp.X_WO = instance.X_WO;
  grasp.tilt_rad = tilt;
  grasp.height_m = c.height_m;
  grasp.clearance_m = at_pose.ray.clearance_m;
  grasp.wrist_yaw_rad = WristYaw(params.ranking.R_W_reference, c.X_WT);
  return grasp;
}

}  // namespace

// The stages in order (see the header): validate, prepare the scene, enumerate the candidates, then per candidate
// the filters, the tests at the pose and the removal; score the accepted ones and rank the best per slot.
absl::StatusOr<GraspPlan> PlanGrasps(const GraspPlannerInput& input, const GraspPlannerParams& params) {
  const StageClock::time_point start = StageClock::now();
  if (absl::Status s = ValidateInput(input, params); !s.ok()) return s;
  if (absl::Status s = ValidateParams(params); !s.ok()) return s;
  GraspPlan plan;
  plan.stats.rejected_by_reason.assign(static_cast<int>(GraspRejection::kNotPlanned) + 1, 0);
  plan.stats.instances_given = static_cast<int>(input.instances.size());
  plan.stats.cloud_points = static_cast<int64_t>(input.cloud_W->size());
  if (input.instances.empty()) {
    plan.verdict = PickVerdict::kBinEmpty;
    plan.stats.total_s = SecondsSince(start);
    return plan;
  }
  absl::StatusOr<GraspPlanningScene> scene = PrepareGraspPlanningScene(input, params, start, &plan.stats);
  if (!scene.ok()) return scene.status();
  const GraspCandidateSet set =
      EnumerateGraspCandidates(input.instances, input.grasp_points, input.X_GT, -input.down_W, params.max_instances);
  BestGraspPerSlot best(static_cast<int>(input.instances.size()), static_cast<int>(input.grasp_points.size()));
  int current_instance = -1;
  bool deadline_passed = false;
  for (const GraspPoseCandidate& c : set.candidates) {
    ++plan.stats.candidates;
    if (c.key.instance != current_instance) {  // the deadline is checked between instances
      current_instance = c.key.instance;
      if (params.deadline.has_value() && StageClock::now() > *params.deadline) deadline_passed = true;
    }
    std::optional<PlannedGrasp> grasp = TestCandidate(c, set.planned, deadline_passed, *scene, input, params, &plan);
    if (!grasp.has_value()) continue;
    grasp->score = GraspScore(*grasp, input.instances[c.key.instance].score,
                              input.grasp_points[c.key.grasp_point].priority, set.height_min_m, set.height_max_m,
                              params);
    ++plan.stats.accepted;
    best.Offer(*grasp);
  }
  if (deadline_passed) {
    return absl::DeadlineExceededError(
        absl::StrCat("PlanGrasps: the deadline passed after ", plan.stats.instances_planned, " instance(s)"));
  }
  plan.stats.instances_planned = set.planned;
  plan.grasps = best.Ranked();
  plan.verdict = plan.grasps.empty() ? PickVerdict::kNoPickablePart : PickVerdict::kGraspsFound;
  plan.stats.total_s = SecondsSince(start);
  return plan;
}

}  // namespace binpick
