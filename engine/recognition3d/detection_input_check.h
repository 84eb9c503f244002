#pragma once
// CheckDetectionInput: the argument checks of DetectParts, before any work: the params' ranges, the cloud's size
// and a units sanity check of the scene's extent against the part's diameter (a cloud in millimetres given as
// metres spans thousands of diameters). Messages say what was wrong and what to do. Stateless; thread-safe.

#include "absl/status/status.h"
#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/part_detector.h"

namespace binpick {

// OK, or InvalidArgument for bad params, an empty or all-NaN cloud or one whose extent does not fit the part
// (wrong units: the message says by how much); ResourceExhausted beyond params.max_input_points.
absl::Status CheckDetectionInput(const PartModel& model, const PointCloud& cloud_S, const DetectionParams& params);

}  // namespace binpick
