#pragma once
// A cell's sensor -> world calibration as the engine's SensorToWorldMapping (engine/pick/sensor_to_world_mapping.h:
// rigid, or per-area when the active PER_AREA calibration is newer than the active SENSOR_TO_WORLD one), for
// PlanPicks and the drift check. Conversions and store look-ups only. Thread-safe (stateless).

#include <string>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "engine/calibration/per_area_calibration.h"
#include "engine/pick/sensor_to_world_mapping.h"
#include "server/resource_repository.h"

namespace binpick::server {

// The mapping of a PER_AREA calibration, or of any other calibration as the rigid transform of its x_ws.
// FailedPrecondition for a PER_AREA calibration without a consistent grid (made by hand: re-solve it with
// `binpick calibrate areas`), InvalidArgument for a bad pose.
absl::StatusOr<SensorToWorldMapping> SensorToWorldMappingFromCalibration(const binpick::v1::Calibration& calibration);

// The engine's per-area calibration stored in a PER_AREA Calibration (grid, global x_ws, areas).
absl::StatusOr<PerAreaCalibration> PerAreaFromProto(const binpick::v1::Calibration& calibration);

// The calibration PlanPicks maps a cell's clouds with: the newer (update_time) of the active SENSOR_TO_WORLD and
// the active PER_AREA calibration (PER_AREA on a tie). FailedPrecondition naming SENSOR_TO_WORLD and the
// commands that make one when the cell has neither.
absl::StatusOr<binpick::v1::Calibration> ActiveSensorToWorldCalibration(const ResourceRepository& repo,
                                                                        const std::string& cell);

}  // namespace binpick::server
