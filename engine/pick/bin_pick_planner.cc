#include "engine/pick/bin_pick_planner.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/cloud/support_planes.h"
#include "engine/common/stopwatch.h"
#include "engine/geometry/angles.h"
#include "engine/grasp/grasp_planner.h"
#include "engine/pick/bin_emptiness.h"
#include "engine/pick/independent_detections.h"
#include "engine/pick/turn_ambiguous_grasps.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/render/debug_overlay_3d.h"

namespace binpick {
namespace {

// One look into the bin: the answer, and the debug picture's contents (drawn in S) for when it is the final one.
struct BinLook {
  PickResult result;
  DebugOverlay3d overlay;
};

const SensorToWorldMapping& MappingOf(const PickRequest& request) {
  static const SensorToWorldMapping kIdentity;
  return request.cell ? request.cell->sensor_to_world : kIdentity;
}

PickRejectionReason ReasonOf(GraspRejection r) {
  switch (r) {
    case GraspRejection::kLowConfidence: return PickRejectionReason::kLowConfidence;
    case GraspRejection::kTilt: return PickRejectionReason::kTilt;
    case GraspRejection::kCloudCollision: return PickRejectionReason::kCloudCollision;
    case GraspRejection::kBinCollision: return PickRejectionReason::kBinCollision;
    case GraspRejection::kApproachPath: return PickRejectionReason::kApproachPath;
    case GraspRejection::kRetreatPath: return PickRejectionReason::kRetreatPath;
    case GraspRejection::kNoSeal: return PickRejectionReason::kNoSeal;
    case GraspRejection::kNotPlanned: return PickRejectionReason::kOverLimit;
    default: return PickRejectionReason::kUnspecified;
  }
}

// What the search leaves out as the bin's surfaces: the cell bin's floor and walls, or without a bin the support
// planes (floor, table) found in the scene, estimated once per pick (`estimated` says so).
struct SearchSupport {
  std::vector<Eigen::Hyperplane<double, 3>> planes_S;
  bool estimated = false;
};

SearchSupport SupportOf(const PickRequest& request, const PointCloud& cloud_S, PickStageClock* clock) {
  SearchSupport support;
  if (request.cell && request.cell->bin) {
    support.planes_S = request.cell->bin->Planes_S(request.cell->sensor_to_world.X_WS());  // floor and walls
    return support;
  }
  const StageClock::time_point t = StageClock::now();
  support.planes_S = EstimateSupportPlanes_S(cloud_S, SupportPlaneParamsFor(*request.part.model));
  support.estimated = true;
  clock->Add("detect.support_planes", SecondsSince(t));
  return support;
}

// The detection budget of one pick, shared by its looks: it ends `total_s` after the first look begins, so a
// widened second look gets what the first left (each look with a budget of its own took up to twice the budget).
struct DetectionBudget {
  StageClock::time_point end;
  double total_s = 0.0;

  DetectionBudget(const PickRequest& request, double seconds_left) {
    const double by_hand_s = request.options.detection_budget_s;
    total_s = by_hand_s > 0 ? std::min(by_hand_s, seconds_left) : BinDetectionBudgetS(seconds_left);
    end = StageClock::now() + std::chrono::duration_cast<StageClock::duration>(std::chrono::duration<double>(total_s));
  }
  double LeftS() const { return std::chrono::duration<double>(end - StageClock::now()).count(); }
  // Whether a widened look is worth starting: at least a quarter of the budget (and 50 ms) is left.
  bool AllowsAnotherLook() const { return LeftS() >= std::max(0.05, 0.25 * total_s); }
};

DetectionParams BinDetectionParams(const PickRequest& request, const SearchSupport& support, int max_detections,
                                   const DetectionBudget& budget) {
  DetectionParams params;
  params.max_instances = max_detections;
  // A budget spent before the look begins still goes to the detector (positive), which then stops at once and says so.
  params.time_budget_s = std::max(1e-9, budget.LeftS());
  if (request.cell && request.cell->bin) {
    params.roi_S = request.cell->bin->Roi_S(request.cell->sensor_to_world.X_WS(), request.part.model->diameter_m());
  }
  params.bin_planes_S = support.planes_S;  // left out of the search
  params.check_turn_overs = request.options.check_turn_overs;
  return params;
}

void AddDetectorTimings(const DetectionResult& found, PickStageClock* clock) {
  clock->Add("detect.prepare", found.prepare_s);
  clock->Add("detect.voting", found.voting_s);
  clock->Add("detect.refine", found.refine_s);
  clock->Add("detect.verify", found.verify_s);
  clock->Add("detect.turn_over", found.turn_over_s);
  if (found.first_detection_s >= 0) clock->Add("detect.first_part", found.first_detection_s);
}

PickDetection BinDetection(const Detection& d, const SensorToWorldMapping& s2w) {
  PickDetection out;
  out.X_WO = s2w.MapPose(d.X_SO);
  out.score = d.score;
  out.inlier_fraction = d.inlier_fraction;
  out.visible_fraction = d.visible_fraction;
  out.p_value = d.p_value;
  out.fit_rms_m = d.icp_rms_m;
  for (const Eigen::Isometry3d& X_SO : d.turn_alternatives_X_SO) {
    out.turn_alternatives_X_WO.push_back(s2w.MapPose(X_SO));
  }
  return out;
}

// What the grasp planner gets: the instances in W, the part, the gripper, the cloud in W, the bin mesh in W.
GraspPlannerInput BinGraspInput(const PickRequest& request, const std::vector<InstancePose>& instances,
                                const PointCloud* cloud_W, const TriangleMesh* bin_mesh_W) {
  GraspPlannerInput input;
  input.instances = instances;
  input.part_mesh_O = request.part.mesh_O;
  input.grasp_points = request.part.grasp_points;
  input.X_GT = request.gripper.X_GT;
  // A suction cup: its lip must seal on the face it lands on.
  if (request.gripper.suction_cup_diameter_m > 0) input.suction_lip_radius_m = 0.5 * request.gripper.suction_cup_diameter_m;
  input.gripper_T = request.gripper.model;
  input.cloud_W = cloud_W;
  input.p_WS = MappingOf(request).X_WS().translation();
  input.bin_mesh_W = bin_mesh_W;
  // Without a cell, "down" is the sensor's viewing axis and everything is in S.
  input.down_W = Eigen::Vector3d(0, 0, request.cell ? -1.0 : 1.0);
  return input;
}

GraspPlannerParams BinGraspParams(const PickRequest& request, const PickStageClock& clock) {
  GraspPlannerParams params;
  if (request.cell && request.cell->max_tilt_rad) params.max_tilt_rad = *request.cell->max_tilt_rad;
  if (!request.cell) params.ranking.R_W_reference = Eigen::Matrix3d::Identity();  // TCP +Z along S +Z
  params.deadline = clock.SteadyDeadline();
  return params;
}

// The plan's grasps and rejections into the look's answer and picture.
void AddPlan(const PickRequest& request, const std::vector<InstancePose>& instances, const GraspPlan& plan,
             BinLook* look) {
  const std::vector<GraspPointModel>& grasp_points = request.part.grasp_points;
  const Eigen::Isometry3d X_SW = MappingOf(request).X_WS().inverse();
  const Eigen::Vector3d c_O = request.part.mesh_O->Bounds().center();
  for (size_t r = 0; r < plan.grasps.size(); ++r) {
    const PlannedGrasp& g = plan.grasps[r];
    PickGrasp out;
    out.detection_id = g.key.instance;
    out.grasp_point = grasp_points[g.key.grasp_point].name;
    out.X_WT = g.X_WT;
    out.score = g.score;
    out.wrist_yaw_rad = g.wrist_yaw_rad;
    out.tilt_rad = g.tilt_rad;
    out.clearance_m = g.clearance_m;
    out.independent_of_detections =
        IndependentDetectionsInBin(instances, g.key.instance, c_O, request.part.model->diameter_m());
    look->overlay.grasps.push_back({static_cast<int>(r) + 1, g.key.instance, X_SW * g.X_WT, out.grasp_point});
    look->result.grasps.push_back(std::move(out));
  }
  for (const RejectedGrasp& rj : plan.rejections) {
    PickRejection out;
    out.reason = ReasonOf(rj.reason);
    out.message = absl::StrCat(GraspRejectionName(rj.reason), ": ", rj.detail);
    out.detection_id = rj.key.instance;
    out.grasp_point = grasp_points[rj.key.grasp_point].name;
    out.X_WT = rj.X_WT;
    look->overlay.rejected.push_back({rj.key.instance, X_SW * rj.X_WT, GraspRejectionName(rj.reason)});
    look->result.rejections.push_back(std::move(out));
  }
}

// Step 4 with a gripper and grasp points: plans the grasps of `instances` (W) in cloud_S; on a detection of
// look->result with turn alternatives only the grasps that are the same at each of them.
absl::Status PlanBinGrasps(const PickRequest& request, const PointCloud& cloud_S,
                           const std::vector<InstancePose>& instances, PickStageClock* clock, BinLook* look) {
  const PointCloud cloud_W = MappingOf(request).MapCloud(cloud_S);
  std::optional<TriangleMesh> bin_mesh_W;
  if (request.cell && request.cell->bin) bin_mesh_W = request.cell->bin->Mesh_W();
  const GraspPlannerInput input = BinGraspInput(request, instances, &cloud_W, bin_mesh_W ? &*bin_mesh_W : nullptr);
  const GraspPlannerParams params = BinGraspParams(request, *clock);
  absl::StatusOr<GraspPlan> plan = PlanGrasps(input, params);
  if (!plan.ok()) return plan.status();
  std::vector<std::vector<Eigen::Isometry3d>> turn_alternatives_X_WO;
  for (const PickDetection& d : look->result.detections) turn_alternatives_X_WO.push_back(d.turn_alternatives_X_WO);
  KeepGraspsTheSameUnderTurns(turn_alternatives_X_WO, request.part.grasp_points, request.gripper.X_GT, &*plan);
  AddPlan(request, instances, *plan, look);
  look->overlay.gripper_mesh_T = &request.gripper.model->collision_mesh_B();
  look->overlay.approach_distance_m = params.removal.approach_distance_m;
  clock->Add("grasps.prepare", plan->stats.prepare_s);
  clock->Add("grasps.prepare.rays", plan->stats.prepare_rays_s);
  clock->Add("grasps.prepare.labels", plan->stats.prepare_labels_s);
  clock->Add("grasps.prepare.scenes", plan->stats.prepare_scenes_s);
  clock->Add("grasps.collision", plan->stats.grasp_test_s);
  clock->Add("grasps.removal", plan->stats.removal_s);
  look->result.status =
      plan->verdict == PickVerdict::kGraspsFound ? PickStatus::kGraspsFound : PickStatus::kNotPickable;
  return absl::OkStatus();
}

// The rejection of a search its budget cut before it found anything: not an empty bin, a retry.
PickRejection BudgetRejection(const DetectionResult& found, const std::string& part_name) {
  PickRejection out;
  out.reason = PickRejectionReason::kBudgetExhausted;
  out.message = absl::StrCat("the search for ", part_name, " ran out of its time budget (in ",
                             found.budget_exhausted_stage, ", after ", found.references_voted, " of ",
                             found.references_available, " reference points) and found none: the bin is not known ",
                             "to be empty; retry, or give the call a later deadline");
  return out;
}

// Step 4 without grasps to plan: the bin's emptiness (never empty when the budget cut the search), or why nothing
// can be planned.
void DecideWithoutPlan(const PickRequest& request, const DetectionResult& found, bool have_instances, BinLook* look) {
  PickResult& result = look->result;
  if (!have_instances) {
    std::optional<PickRejection> surface =
        UnrecognizedSurface(*result.unexplained_points, request.cell && request.cell->bin, *request.part.model,
                            request.part.name);
    result.status = surface || found.budget_exhausted ? PickStatus::kNotPickable : PickStatus::kNoParts;
    if (surface) result.rejections.push_back(std::move(*surface));
    if (found.budget_exhausted) result.rejections.push_back(BudgetRejection(found, request.part.name));
    return;
  }
  PickRejection none;
  const bool no_gripper = request.gripper.model == nullptr;
  none.reason = no_gripper ? PickRejectionReason::kNoGripper : PickRejectionReason::kNoGraspPoints;
  none.message = no_gripper ? "no gripper named (request or cell default): grasps need one to be collision-checked"
                            : absl::StrCat(request.part.name, " defines no grasp points");
  result.rejections.push_back(std::move(none));
  result.status = PickStatus::kNotPickable;
}

// Steps 2-4 with at most max_detections instances.
absl::StatusOr<BinLook> LookIntoBin(const PickRequest& request, const PointCloud& cloud_S,
                                    const SearchSupport& support, const DetectionBudget& budget, int max_detections,
                                    PickStageClock* clock) {
  const DetectionParams params = BinDetectionParams(request, support, max_detections, budget);
  absl::StatusOr<DetectionResult> found = DetectParts(*request.part.model, cloud_S, params);
  if (!found.ok()) return found.status();
  AddDetectorTimings(*found, clock);
  if (absl::Status s = clock->Done("detect"); !s.ok()) return s;

  BinLook look;
  look.result.frame = request.cell ? PickFrame::kWorld : PickFrame::kSensor;
  std::vector<InstancePose> instances;
  for (size_t i = 0; i < found->detections.size(); ++i) {
    const Detection& d = found->detections[i];
    look.result.detections.push_back(BinDetection(d, MappingOf(request)));
    instances.push_back({look.result.detections.back().X_WO, d.inlier_fraction});
    look.overlay.instances.push_back({static_cast<int>(i), d.X_SO, d.score});
  }
  look.result.unexplained_points = found->unexplained_points;
  look.result.budget_exhausted = found->budget_exhausted;
  look.result.budget_exhausted_stage = found->budget_exhausted_stage;
  if (support.estimated) look.result.estimated_support_planes = static_cast<int>(support.planes_S.size());
  if (instances.empty() || request.gripper.model == nullptr || request.part.grasp_points.empty()) {
    DecideWithoutPlan(request, *found, !instances.empty(), &look);
  } else if (absl::Status s = PlanBinGrasps(request, cloud_S, instances, clock, &look); !s.ok()) {
    return s;
  }
  if (absl::Status s = clock->Done("grasps"); !s.ok()) return s;
  return look;
}

// The corners of the cell's bin (walls included, floor to rim) in S: the debug picture is zoomed onto them.
std::vector<Eigen::Vector3d> BinCorners_S(const PickCell& cell) {
  const CellBin& bin = *cell.bin;
  const Eigen::Isometry3d X_SB = cell.sensor_to_world.X_WS().inverse() * bin.X_WB();
  const Eigen::Vector2d half = 0.5 * bin.inner_size_m().head<2>() + Eigen::Vector2d::Constant(bin.wall_thickness_m());
  std::vector<Eigen::Vector3d> corners_S;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      for (double z : {0.0, bin.inner_size_m().z()}) {
        corners_S.push_back(X_SB * Eigen::Vector3d(sx * half.x(), sy * half.y(), z));
      }
    }
  }
  return corners_S;
}

absl::StatusOr<std::string> BinDebugPng(const PickRequest& request, const PointCloud& cloud_S, BinLook* look) {
  const std::optional<PinholeCamera>& camera = request.scene.camera;
  absl::StatusOr<DebugView3d> view = ChooseDebugView3d(cloud_S, camera ? &*camera : nullptr);
  if (!view.ok()) return view.status();
  if (request.cell && request.cell->bin) *view = ZoomDebugView3d(*view, BinCorners_S(*request.cell));
  DebugOverlay3d& overlay = look->overlay;
  overlay.part_mesh_O = request.part.mesh_O;
  overlay.caption = absl::StrCat(request.part.name, "  ", overlay.instances.size(), " found, ",
                                 overlay.grasps.size(), " grasps, ", overlay.rejected.size(), " rejected  ",
                                 PickStatusName(look->result.status));
  return RenderDebugOverlay3dPng(cloud_S, *view, overlay);
}

}  // namespace

SupportPlaneParams SupportPlaneParamsFor(const PartModel& model) {
  SupportPlaneParams params;
  params.distance_m = std::max(0.001, 0.015 * model.diameter_m());
  params.min_extent_m = 1.5 * model.diameter_m();
  return params;
}

double BinDetectionBudgetS(double seconds_left) { return std::max(0.05, std::min(2.0, 0.8 * seconds_left)); }

bool ShouldWidenBinSearch(const PickOptions& options, const PickResult& result) {
  return options.max_detections == 0 && result.status == PickStatus::kNotPickable &&
         static_cast<int>(result.detections.size()) >= kDefaultBinDetections;
}

absl::StatusOr<PickResult> PlanBinPicks(const PickRequest& request, PickStageClock* clock) {
  if (request.scene.cloud == nullptr || request.part.model == nullptr || request.part.mesh_O == nullptr) {
    return absl::InvalidArgumentError("a 3D pick needs the scene cloud and the part's model and mesh");
  }
  std::optional<PointCloud> from_world;
  if (request.scene.cloud_in_world) {
    if (!request.cell) {
      return absl::InvalidArgumentError("cloud.in_world needs a cell: its calibration maps world back to the sensor");
    }
    from_world = TransformCloud(*request.scene.cloud, request.cell->sensor_to_world.X_WS().inverse());
  }
  const PointCloud& cloud_S = from_world ? *from_world : *request.scene.cloud;
  const int first = request.options.max_detections > 0 ? request.options.max_detections : kDefaultBinDetections;
  const SearchSupport support = SupportOf(request, cloud_S, clock);
  const DetectionBudget budget(request, clock->SecondsLeft());
  absl::StatusOr<BinLook> look = LookIntoBin(request, cloud_S, support, budget, first, clock);
  if (!look.ok()) return look.status();
  if (ShouldWidenBinSearch(request.options, look->result) && clock->Done("widen").ok() &&
      budget.AllowsAnotherLook()) {
    absl::StatusOr<BinLook> wider = LookIntoBin(request, cloud_S, support, budget, kWidenedBinDetections, clock);
    if (wider.ok()) look = std::move(wider);  // else (the deadline passed during the second look) the first stands
  }
  if (request.options.debug_png) {
    absl::StatusOr<std::string> png = BinDebugPng(request, cloud_S, &*look);
    if (!png.ok()) return png.status();
    look->result.debug_png = std::move(*png);
    if (absl::Status s = clock->Done("debug_png"); !s.ok()) return s;
  }
  return std::move(look->result);
}

}  // namespace binpick
