#include "engine/grasp/grasp_planner.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/common/stopwatch.h"

namespace binpick {
namespace {

using Clock = StageClock;

struct Candidate {
  GraspCandidateKey key;
  Eigen::Isometry3d X_WT;
  double height_m = 0.0;
};

}  // namespace

const char* GraspRejectionName(GraspRejection reason) {
  switch (reason) {
    case GraspRejection::kUnspecified: return "UNSPECIFIED";
    case GraspRejection::kLowConfidence: return "LOW_CONFIDENCE";
    case GraspRejection::kTilt: return "TILT";
    case GraspRejection::kCloudCollision: return "CLOUD_COLLISION";
    case GraspRejection::kBinCollision: return "BIN_COLLISION";
    case GraspRejection::kApproachPath: return "APPROACH_PATH";
    case GraspRejection::kRetreatPath: return "RETREAT_PATH";
    case GraspRejection::kNoSeal: return "NO_SEAL";
    case GraspRejection::kNotPlanned: return "NOT_PLANNED";
  }
  return "UNSPECIFIED";
}

const char* PickVerdictName(PickVerdict verdict) {
  switch (verdict) {
    case PickVerdict::kGraspsFound: return "GRASPS_FOUND";
    case PickVerdict::kBinEmpty: return "BIN_EMPTY";
    case PickVerdict::kNoPickablePart: return "NO_PICKABLE_PART";
  }
  return "UNSPECIFIED";
}

SuctionSealResult TestSuctionSeal(const RayCloud& cloud, const Eigen::Isometry3d& X_WG, int picked_instance,
                                  double lip_radius_m, const SuctionSealParams& params) {
  SuctionSealResult result;
  const float r = static_cast<float>(lip_radius_m);
  const float r_in = static_cast<float>(params.inner_radius_fraction * lip_radius_m);
  const float above = static_cast<float>(params.above_m), below = static_cast<float>(params.below_m);
  const float flat = static_cast<float>(params.flatness_m);
  const int sectors = std::max(1, params.sectors);
  const Eigen::AlignedBox3f box_G(Eigen::Vector3f(-r, -r, -above), Eigen::Vector3f(r, r, below));
  const Eigen::Isometry3f X_GW = X_WG.inverse().cast<float>();
  const Eigen::Vector3f s_G = X_GW * cloud.p_WS().cast<float>();  // the sensor, in G (above the face: z < 0)
  std::vector<int> support(sectors, 0);
  if (!(s_G.z() < 0.0f)) return result;  // the face turns away from the sensor: nothing under the lip is seen
  cloud.ForEachPointWhoseRayMayReach(box_G, X_WG, [&](int32_t i) {
    // What the sensor sees where its line of sight through this point crosses the face plane.
    const Eigen::Vector3f p = X_GW * cloud.point_W(i);
    if (p.z() < -above || p.z() > below || !(p.z() - s_G.z() > 0.0f)) return true;
    const Eigen::Vector3f q = s_G + (-s_G.z() / (p.z() - s_G.z())) * (p - s_G);
    const float rho = std::hypot(q.x(), q.y());
    if (rho > r || rho < r_in) return true;
    ++result.points;
    if (std::abs(p.z()) <= flat && cloud.ExplainedBy(i, picked_instance)) {
      const double a = std::atan2(q.y(), q.x()) + M_PI;  // [0, 2 pi]
      ++support[std::min(sectors - 1, static_cast<int>(a / (2.0 * M_PI) * sectors))];
    } else {
      ++result.leaks;
    }
    return true;
  });
  result.sectors_supported = static_cast<int>(std::count_if(support.begin(), support.end(), [](int n) { return n > 0; }));
  result.seals = result.points > 0 && result.sectors_supported >= std::min(params.min_sectors, sectors) &&
                 result.leaks <= params.max_leak_fraction * result.points;
  return result;
}

absl::StatusOr<GraspPlan> PlanGrasps(const GraspPlannerInput& input, const GraspPlannerParams& params) {
  const Clock::time_point start = Clock::now();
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
  if (!(params.max_tilt_rad >= 0.0) || params.max_instances < 0 || !(params.clearance_cap_m > 0.0) ||
      !(params.removal.step_m > 0.0) || params.removal.approach_distance_m < 0.0 ||
      params.removal.retreat_distance_m < 0.0) {
    return absl::InvalidArgumentError(
        "PlanGrasps: max_tilt_rad, approach/retreat distances must be >= 0, step and clearance_cap > 0, "
        "max_instances >= 0");
  }

  GraspPlan plan;
  plan.stats.rejected_by_reason.assign(static_cast<int>(GraspRejection::kNotPlanned) + 1, 0);
  plan.stats.instances_given = static_cast<int>(input.instances.size());
  plan.stats.cloud_points = static_cast<int64_t>(input.cloud_W->size());
  if (input.instances.empty()) {
    plan.verdict = PickVerdict::kBinEmpty;
    plan.stats.total_s = SecondsSince(start);
    return plan;
  }

  // Prepare once per call: rays, index, labels, the bin scene and the held part's collision model.
  absl::StatusOr<RayCloud> cloud = RayCloud::Build(*input.cloud_W, input.p_WS, params.ray_cloud);
  if (!cloud.ok()) return cloud.status();
  plan.stats.prepare_rays_s = SecondsSince(start);
  const Clock::time_point labels_start = Clock::now();
  std::vector<Eigen::Isometry3d> X_WO_all;
  for (const InstancePose& instance : input.instances) X_WO_all.push_back(instance.X_WO);
  if (absl::Status s = cloud->LabelInstances(*input.part_mesh_O, X_WO_all, params.labels); !s.ok()) return s;
  plan.stats.filled_points = cloud->num_filled_points();
  plan.stats.prepare_labels_s = SecondsSince(labels_start);
  const Clock::time_point scenes_start = Clock::now();
  std::unique_ptr<BinCollisionScene> bin;
  if (input.bin_mesh_W != nullptr) {
    absl::StatusOr<BinCollisionScene> b = BinCollisionScene::Build(*input.bin_mesh_W);
    if (!b.ok()) return b.status();
    bin = std::make_unique<BinCollisionScene>(std::move(*b));
  }
  GripperCollisionModelParams held_params;
  held_params.margin_m = params.held_part_margin_m;
  held_params.clearance_levels_m.clear();
  absl::StatusOr<GripperCollisionModel> held =
      GripperCollisionModel::Build(*input.part_mesh_O, Eigen::Isometry3d::Identity(), held_params);
  if (!held.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("PlanGrasps: the part mesh: ", held.status().message()));
  }
  plan.stats.prepare_scenes_s = SecondsSince(scenes_start);
  plan.stats.prepare_s = SecondsSince(start);

  // Instances best first; then all candidate poses (for the height normalisation).
  std::vector<int> order(input.instances.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return input.instances[a].score > input.instances[b].score; });
  const int planned = params.max_instances > 0 ? std::min<int>(params.max_instances, order.size())
                                               : static_cast<int>(order.size());
  const Eigen::Vector3d up_W = -input.down_W;
  std::vector<std::vector<Eigen::Isometry3d>> frames_OG(input.grasp_points.size());
  for (size_t g = 0; g < input.grasp_points.size(); ++g) frames_OG[g] = SymmetricGraspFrames(input.grasp_points[g]);
  std::vector<Candidate> candidates;
  double h_min = INFINITY, h_max = -INFINITY;
  for (int rank = 0; rank < static_cast<int>(order.size()); ++rank) {
    const int i = order[rank];
    for (size_t g = 0; g < frames_OG.size(); ++g) {
      for (size_t v = 0; v < frames_OG[g].size(); ++v) {
        Candidate c;
        c.key = {i, static_cast<int>(g), static_cast<int>(v)};
        c.X_WT = input.instances[i].X_WO * frames_OG[g][v] * input.X_GT;
        c.height_m = (input.instances[i].X_WO * frames_OG[g][v]).translation().dot(up_W);  // G, on the part
        if (rank < planned) {
          h_min = std::min(h_min, c.height_m);
          h_max = std::max(h_max, c.height_m);
        }
        candidates.push_back(c);
      }
    }
  }

  RemovalScene removal_scene;
  removal_scene.gripper_T = input.gripper_T;
  removal_scene.held_part_O = &*held;
  removal_scene.cloud = &*cloud;
  removal_scene.bin = bin.get();
  removal_scene.up_W = up_W;
  removal_scene.culling = params.culling;
  CloudRayTestOptions grasp_options;
  grasp_options.culling = params.culling;
  grasp_options.measure_clearance = params.measure_clearance;

  auto reject = [&plan](const Candidate& c, GraspRejection reason, std::string detail) {
    plan.rejections.push_back({c.key, c.X_WT, reason, std::move(detail)});
    ++plan.stats.rejected_by_reason[static_cast<int>(reason)];
    ++plan.stats.rejected;
  };
  // Best accepted variant per (instance, grasp point).
  std::vector<std::vector<std::optional<PlannedGrasp>>> best(
      input.instances.size(), std::vector<std::optional<PlannedGrasp>>(input.grasp_points.size()));
  int current_instance = -1;
  bool deadline_passed = false;
  for (const Candidate& c : candidates) {
    ++plan.stats.candidates;
    const InstancePose& instance = input.instances[c.key.instance];
    const int rank = static_cast<int>(std::find(order.begin(), order.end(), c.key.instance) - order.begin());
    if (c.key.instance != current_instance) {
      current_instance = c.key.instance;
      if (params.deadline.has_value() && Clock::now() > *params.deadline) deadline_passed = true;
    }
    if (rank >= planned || deadline_passed) {
      reject(c, GraspRejection::kNotPlanned, deadline_passed ? "deadline passed" : "beyond max_instances");
      continue;
    }
    if (instance.score < params.min_instance_score) {
      reject(c, GraspRejection::kLowConfidence,
             absl::StrCat("score ", instance.score, " < ", params.min_instance_score));
      continue;
    }
    const Eigen::Vector3d approach_W = c.X_WT.linear().col(2);
    const double tilt = std::acos(std::clamp(approach_W.dot(input.down_W), -1.0, 1.0));
    if (tilt > params.max_tilt_rad + 1e-9) {
      reject(c, GraspRejection::kTilt,
             absl::StrCat("tilt ", tilt * 180.0 / M_PI, " deg > ", params.max_tilt_rad * 180.0 / M_PI, " deg"));
      continue;
    }
    Clock::time_point t0 = Clock::now();
    if (input.suction_lip_radius_m > 0.0) {
      const SuctionSealResult seal = TestSuctionSeal(*cloud, c.X_WT * input.X_GT.inverse(), c.key.instance,
                                                     input.suction_lip_radius_m, params.seal);
      if (!seal.seals) {
        plan.stats.grasp_test_s += SecondsSince(t0);
        reject(c, GraspRejection::kNoSeal,
               absl::StrCat("the lip does not seal: ", seal.sectors_supported, " of ", params.seal.sectors,
                            " sectors on the face, ", seal.leaks, " of ", seal.points, " points off it"));
        continue;
      }
    }
    grasp_options.picked_instance = c.key.instance;
    if (input.suction_lip_radius_m > 0.0) {
      // The cup rests on the face (G's x-y plane): what lies beyond it (a flush neighbour beside the lip, the
      // margin and the press below the lip) is not a collision; the seal test above owns the lip's footprint.
      const Eigen::Isometry3d X_WG = c.X_WT * input.X_GT.inverse();
      const Eigen::Vector3d n_W = X_WG.linear().col(2);
      grasp_options.ignore_beyond_plane = true;
      grasp_options.plane_normal_W = n_W.cast<float>();
      grasp_options.plane_offset_W = static_cast<float>(n_W.dot(X_WG.translation()) - params.seal.above_plane_free_m);
      removal_scene.gripper_ignores_beyond_plane = true;
      removal_scene.plane_normal_W = grasp_options.plane_normal_W;
      removal_scene.plane_offset_W = grasp_options.plane_offset_W;
    }
    // The known bin first: a tilted approach swings the wrist into a wall, whose points the cloud shows too; the
    // bin names the cause, the cloud test then finds what the bin model does not know (parts, unknown space).
    if (bin != nullptr && bin->Intersects(*input.gripper_T, c.X_WT)) {
      plan.stats.grasp_test_s += SecondsSince(t0);
      reject(c, GraspRejection::kBinCollision, "the gripper intersects the bin");
      continue;
    }
    const CloudRayTestResult ray = TestBodyAgainstCloud(*input.gripper_T, *cloud, c.X_WT, grasp_options);
    plan.stats.rays_cast += ray.rays_cast;
    plan.stats.points_culled += ray.points_culled;
    plan.stats.points_tested += ray.points_total - ray.points_culled - ray.points_excluded;
    plan.stats.grasp_test_s += SecondsSince(t0);
    if (ray.collides()) {
      // The test stops at the first ray that hits, so no count is given.
      reject(c, GraspRejection::kCloudCollision,
             "the cloud reaches into the gripper (a point's ray, through the occupied or unknown space behind it, hits it)");
      continue;
    }
    t0 = Clock::now();
    const RemovalSimulationResult removal =
        SimulateRemoval(removal_scene, c.X_WT, instance.X_WO, c.key.instance, params.removal);
    plan.stats.removal_s += SecondsSince(t0);
    plan.stats.rays_cast += removal.rays_cast;
    plan.stats.points_culled += removal.points_culled;
    using Failure = RemovalSimulationResult::Failure;
    if (removal.failure == Failure::kApproachCloud || removal.failure == Failure::kApproachBin) {
      reject(c, GraspRejection::kApproachPath,
             absl::StrCat(removal.failure == Failure::kApproachBin ? "bin" : "cloud", " blocks the approach ",
                          std::round(removal.failed_at_m * 1e3), " mm after the pre-grasp pose"));
      continue;
    }
    if (!removal.clear()) {
      reject(c, GraspRejection::kRetreatPath,
             absl::StrCat(removal.failure == Failure::kRetreatBin ? "bin" : "cloud", " blocks the retreat at ",
                          std::round(removal.failed_at_m * 1e3), " mm"));
      continue;
    }
    PlannedGrasp grasp;
    grasp.key = c.key;
    grasp.X_WT = c.X_WT;
    grasp.X_WO = instance.X_WO;
    grasp.tilt_rad = tilt;
    grasp.height_m = c.height_m;
    grasp.clearance_m = ray.clearance_m;
    const Eigen::Matrix3d R_ref_T = params.ranking.R_W_reference.transpose() * c.X_WT.rotation();
    grasp.wrist_yaw_rad = std::atan2(R_ref_T(1, 0), R_ref_T(0, 0));
    const double height_rel = h_max > h_min ? (c.height_m - h_min) / (h_max - h_min) : 0.5;
    const double tilt_rel = params.max_tilt_rad > 0.0 ? 1.0 - tilt / params.max_tilt_rad : 1.0;
    const double clearance_rel = std::min(ray.clearance_m, params.clearance_cap_m) / params.clearance_cap_m;
    grasp.score = params.confidence_weight * instance.score + params.height_weight * height_rel +
                  params.tilt_weight * tilt_rel + params.clearance_weight * clearance_rel +
                  params.ranking.priority_weight * input.grasp_points[c.key.grasp_point].priority -
                  params.ranking.wrist_weight_per_rad * std::abs(grasp.wrist_yaw_rad);
    ++plan.stats.accepted;
    auto& slot = best[c.key.instance][c.key.grasp_point];
    if (!slot.has_value() || grasp.score > slot->score + 1e-12) slot = grasp;
  }
  if (deadline_passed) {
    return absl::DeadlineExceededError(
        absl::StrCat("PlanGrasps: the deadline passed after ", plan.stats.instances_planned, " instance(s)"));
  }
  plan.stats.instances_planned = planned;
  for (const auto& per_instance : best) {
    for (const auto& slot : per_instance) {
      if (slot.has_value()) plan.grasps.push_back(*slot);
    }
  }
  std::stable_sort(plan.grasps.begin(), plan.grasps.end(), [](const PlannedGrasp& a, const PlannedGrasp& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.key.instance != b.key.instance) return a.key.instance < b.key.instance;
    return a.key.grasp_point < b.key.grasp_point;
  });
  plan.verdict = plan.grasps.empty() ? PickVerdict::kNoPickablePart : PickVerdict::kGraspsFound;
  plan.stats.total_s = SecondsSince(start);
  return plan;
}

}  // namespace binpick
