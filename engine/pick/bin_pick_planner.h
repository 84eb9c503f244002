#pragma once
// The 3D pick (seed 000): part instances in a range scan of a bin, grasps collision-checked against the scene.
//   1. The scene in S (a cloud given in W is mapped back with the cell's X_WS).
//   2. Detection (engine/recognition3d/part_detector.h) of up to max_detections instances (default
//      kDefaultBinDetections) within a time budget of 80 % of the time left (0.05..2 s); with a cell bin the search
//      looks inside the bin only (CellBin::Roi_S) and leaves its floor and walls out (CellBin::Planes_S); without
//      one it leaves out the support planes (floor, table) it finds in the scene (EstimateSupportPlanes_S,
//      reported as PickResult::estimated_support_planes). A search its budget cut says so (budget_exhausted) and,
//      having found nothing, answers NOT_PICKABLE with BUDGET_EXHAUSTED, never NO_PARTS.
//   3. Each detection X_SO becomes X_WO through the cell's calibration (SensorToWorldMapping::MapPose).
//   4. Status: no instance -> NOT_PICKABLE with UNRECOGNIZED_SURFACE when the bin holds unexplained surface
//      (engine/pick/bin_emptiness.h), else NO_PARTS; no gripper or no grasp points -> NOT_PICKABLE (NO_GRIPPER,
//      NO_GRASP_POINTS); else the grasp planner (engine/grasp/grasp_planner.h) against the cloud in W and the bin
//      mesh decides GRASPS_FOUND or NOT_PICKABLE, its rejections reported with their reasons. Each grasp lists
//      the instances too far away to touch its part (engine/pick/independent_detections.h).
//   5. Widening: when the request leaves the number open and the first look finds kDefaultBinDetections parts
//      none of which is pickable (all tilted, all buried), kWidenedBinDetections are looked at before the answer
//      says NOT_PICKABLE; when time runs out before or during the second look, the first answer stands. Both looks
//      share one detection budget: the second gets what the first left, and starts only with a quarter of it left.
// Without a cell the answer is in S: "down" is the sensor's viewing axis (+Z_S) and the wrist reference is S.
// Stages marked on the clock: detect (detect.prepare/voting/refine/verify/first_part), grasps (grasps.prepare/
// collision/removal), widen, debug_png. Free functions; thread-safe (models shared read-only); deterministic.

#include "absl/status/statusor.h"
#include "engine/cloud/support_planes.h"
#include "engine/pick/pick_request.h"
#include "engine/pick/pick_result.h"
#include "engine/pick/pick_stage_clock.h"

namespace binpick {

// Instances the first look finds at most when the request leaves the number open, and the widened second look.
inline constexpr int kDefaultBinDetections = 4;
inline constexpr int kWidenedBinDetections = 3 * kDefaultBinDetections;

// The support-plane search of a pick without a bin, scaled to the part: an inlier band of 1.5 % of its diameter
// (at least 1 mm), a support larger than 1.5 diameters both ways.
SupportPlaneParams SupportPlaneParamsFor(const PartModel& model);

// The detector's time budget for `seconds_left` to the deadline: 80 % of it, within [0.05, 2] s.
double BinDetectionBudgetS(double seconds_left);

// Whether the first look's `result` (made with `options`) calls for the widened second look (see step 5).
bool ShouldWidenBinSearch(const PickOptions& options, const PickResult& result);

// The 3D pick of `request` (scene.cloud, part.model and part.mesh_O required: InvalidArgument otherwise; also for
// a cloud in W without a cell). Errors of the detector and planner as they report them; DeadlineExceeded when the
// clock's deadline passes between stages.
absl::StatusOr<PickResult> PlanBinPicks(const PickRequest& request, PickStageClock* clock);

}  // namespace binpick
