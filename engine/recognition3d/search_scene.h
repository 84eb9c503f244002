#pragma once
// PrepareSearchScene: the points DetectParts searches: the scene cloud cropped to the search box roi_S, voxel
// subsampled at the model's sampling step (or sampling_step_rel of the diameter), with unit normals toward the
// sensor (PrepareScene), less the points on the bin's floor and walls (within bin_plane_clearance_rel of the
// diameter of a bin plane, or behind it). A floor or wall is larger than any flat face of the part and matches all of
// them, and voting on it costs most of the time; verification still sees the whole cloud. Stateless; thread-safe.

#include <cstdint>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/part_detector.h"

namespace binpick {

// The search's points of cloud_S (metres, S with the sensor at the origin), unorganized, in S; the number of
// prepared points left out as the bin's surfaces in *bin_points. PrepareScene's errors.
absl::StatusOr<PointCloud> PrepareSearchScene(const PartModel& model, const PointCloud& cloud_S,
                                              const DetectionParams& params, int64_t* bin_points);

}  // namespace binpick
