#pragma once
// The cell loop's side of the binpick.v1 messages: the PlanPicks request for an acquired frame, the
// ReportPickOutcome request for an executed grasp, and reply poses as isometries. Stateless.

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "binpick/v1/picks.pb.h"
#include "clients/cell/cell_loop_options.h"
#include "clients/cell/sensor_source.h"

namespace binpick::cell {

// The pose X_AB a message states (position in metres, unit quaternion w, x, y, z; normalized here). InvalidArgument
// when the position is not 3 finite numbers or the quaternion not 4 finite numbers of norm 1 within 1e-3: a missing
// position is not (0, 0, 0) and a missing or zero quaternion is not the identity rotation (a robot must never be
// sent there).
absl::StatusOr<Eigen::Isometry3d> IsometryFromProto(const binpick::v1::Pose& X_AB);

// PlanPicks for `frame` on the options' cell, part and gripper: a cloud frame as a packed cloud in metres (in world
// with the sensor origin when the frame is), a depth frame as a depth image with its pinhole intrinsics (as
// `binpick pick --depth --intrinsics` sends it), otherwise as an image (GRAY8 with its size when raw).
// Takes the frame's bytes.
binpick::v1::PlanPicksRequest PlanPicksRequestFor(const CellLoopOptions& options, SensorFrame&& frame);

// The message of a pose X_AB (position in metres, quaternion w, x, y, z).
binpick::v1::Pose PoseToProto(const Eigen::Isometry3d& X_AB);

// The outcome of executing `grasp` of `reply`: success when the gripper held the part. The part is the reply's
// (the cell's default resolved by the server), else the options'.
binpick::v1::ReportPickOutcomeRequest PickOutcomeReport(const CellLoopOptions& options,
                                                        const binpick::v1::PlanPicksResponse& reply,
                                                        const binpick::v1::Grasp& grasp, bool held);

// A grasp of `reply` whose move the cell's own check refused (never sent): outcome NOT_ATTEMPTED, `why` as the
// reason; the server neither counts it as a failed grasp nor avoids the grasp point for it.
binpick::v1::ReportPickOutcomeRequest NotAttemptedReport(const CellLoopOptions& options,
                                                         const binpick::v1::PlanPicksResponse& reply,
                                                         const binpick::v1::Grasp& grasp, const absl::Status& why);

}  // namespace binpick::cell
