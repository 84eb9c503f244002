#pragma once
// A cell's sensor -> world calibration as the engine's SensorToWorldMapping (engine/pick/sensor_to_world_mapping.h:
// rigid, per-area when the active PER_AREA calibration is the newest, or X_WS = X_WE * X_ES for a sensor on the
// robot flange when the newest is an eye-in-hand HAND_EYE one), for PlanPicks and the drift check. Conversions and
// store look-ups only. Thread-safe (stateless).

#include <string>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "engine/calibration/per_area_calibration.h"
#include "engine/pick/sensor_to_world_mapping.h"
#include "server/resource_repository.h"

namespace binpick::server {

// Where a calibration says the sensor is: fixed in world (SENSOR_TO_WORLD, PER_AREA, HAND_EYE solved eye-to-hand)
// or riding on the robot flange E (HAND_EYE solved eye-in-hand: hand_eye.mode, or, for a HAND_EYE calibration
// made by hand without a mode, X_ES given and X_WS not).
enum class SensorMount { kFixed, kOnFlange };
SensorMount SensorMountOf(const binpick::v1::Calibration& calibration);

// The mapping of a PER_AREA calibration, or of any other fixed-sensor calibration as the rigid transform of its
// x_ws. FailedPrecondition for a PER_AREA calibration without a consistent grid (made by hand: re-solve it with
// `binpick calibrate areas`) and for an eye-in-hand one (its X_WS depends on the flange pose of each scan: use
// SensorToWorldMappingForScan), InvalidArgument for a bad pose.
absl::StatusOr<SensorToWorldMapping> SensorToWorldMappingFromCalibration(const binpick::v1::Calibration& calibration);

// The mapping of one scan: a fixed sensor's (as above), or X_WS = X_WE * X_ES for a sensor on the flange, with
// `x_we` the flange pose at capture (PlanPicksRequest.x_we; nullptr when the request has none).
// FailedPrecondition for an eye-in-hand calibration without x_we (saying what to send); InvalidArgument for x_we
// with a fixed-sensor calibration (the robot believes the camera rides on it and the cell's calibration says it
// does not: one of them is wrong, and mapping the cloud either way could send the robot to a wrong place), for an
// x_we without both fields, a non-finite value or a non-unit quaternion.
absl::StatusOr<SensorToWorldMapping> SensorToWorldMappingForScan(const binpick::v1::Calibration& calibration,
                                                                 const binpick::v1::Pose* x_we);

// The engine's per-area calibration stored in a PER_AREA Calibration (grid, global x_ws, areas).
absl::StatusOr<PerAreaCalibration> PerAreaFromProto(const binpick::v1::Calibration& calibration);

// The calibration PlanPicks maps a cell's clouds with: the newest (update_time) of the active SENSOR_TO_WORLD, the
// active PER_AREA and the active HAND_EYE calibration (on a tie PER_AREA, then SENSOR_TO_WORLD, then HAND_EYE).
// FailedPrecondition naming SENSOR_TO_WORLD and the commands that make one when the cell has none of them.
absl::StatusOr<binpick::v1::Calibration> ActiveSensorToWorldCalibration(const ResourceRepository& repo,
                                                                        const std::string& cell);

}  // namespace binpick::server
