#pragma once
// Conversions between binpick.v1 messages and engine types. No geometry beyond re-expressing values.

#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "binpick/v1/common.pb.h"
#include "binpick/v1/parts.pb.h"
#include "engine/grasp/grasp_candidates.h"
#include "engine/recognition3d/part_model.h"

namespace binpick::server {

// Unset pose = identity. InvalidArgument naming `what` for malformed poses.
absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const binpick::v1::Pose& pose, const char* what);
binpick::v1::Pose PoseToProto(const Eigen::Isometry3d& X_AB);

// Metres per unit of a LengthUnit; 0 for LENGTH_UNIT_UNSPECIFIED (the caller says what to set).
double MetresPerUnit(binpick::v1::LengthUnit unit);

// A part's symmetry as the recognition's PartSymmetry (axis in O).
PartSymmetry PartSymmetryFromProto(const binpick::v1::Symmetry& symmetry);

// The part's grasp points as engine models (validated on write, so this does not fail for stored parts).
absl::StatusOr<std::vector<GraspPointModel>> GraspPointsFromPart(const binpick::v1::Part& part);

// H_WI (image px -> world plane metres) of a HOMOGRAPHY calibration.
cv::Matx33d HomographyFromCalibration(const binpick::v1::Calibration& calibration);

}  // namespace binpick::server
