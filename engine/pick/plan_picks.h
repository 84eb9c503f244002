#pragma once
// PlanPicks: the engine's pick, one entry point for both paths. The caller (the server's PickService) resolves the
// cell, part, gripper and calibration, decodes the sensor data, loads the cached models into a PickRequest and
// converts the PickResult back; every pick decision is made here:
//   - a cloud -> the 3D pick (engine/pick/bin_pick_planner.h: bin ROI and planes, detection budget, calibration
//     mapping, emptiness, gripper and grasp point checks, grasp planning, widening, independent detections),
//   - a gray image -> the 2D pick (engine/pick/belt_pick_planner.h: detection on the belt plane, planar poses,
//     grasp ranking, tilt and recent-failure filter, image-quality status),
// then the debug picture when asked for and the "total" stage on the clock.
// Free function; thread-safe; deterministic (the same request gives the same answer, within the time budget).

#include "absl/status/statusor.h"
#include "engine/pick/pick_request.h"
#include "engine/pick/pick_result.h"
#include "engine/pick/pick_stage_clock.h"

namespace binpick {

// Most detections a request may ask for.
inline constexpr int kMaxPickDetections = 100;

// InvalidArgument when max_detections is outside 0..kMaxPickDetections (callers may check before loading).
absl::Status ValidatePickOptions(const PickOptions& options);

// InvalidArgument unless every pose the pick relies on (X_GT, the calibration's X_WS, the bin's X_WB) is a rigid
// transform: the engine assumes it everywhere (inverses as transposes, frames composed without re-orthonormalising).
absl::Status ValidatePickPoses(const PickRequest& request);

// InvalidArgument when the scene has neither or both of a cloud and an image, for bad options or poses; otherwise as
// PlanBinPicks / PlanBeltPicks.
absl::StatusOr<PickResult> PlanPicks(const PickRequest& request, PickStageClock* clock);

}  // namespace binpick
