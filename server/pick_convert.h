#pragma once
// Conversions between the PlanPicks messages and the engine's pick types (engine/pick/pick_request.h,
// pick_result.h): the request's sensor data decoded, the cell and gripper as the engine sees them, the store's
// failures, and the engine's answer back into the reply. No decisions: those are the engine's. Thread-safe.

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "binpick/v1/cells.pb.h"
#include "binpick/v1/grippers.pb.h"
#include "binpick/v1/picks.pb.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/cloud/point_cloud.h"
#include "engine/pick/pick_request.h"
#include "engine/pick/pick_result.h"
#include "engine/pick/pick_stage_clock.h"
#include "server/store/store.h"

namespace binpick::server {

// The request's cloud or depth image, decoded (metres).
struct DecodedCloud {
  PointCloud cloud;                     // in S, or in W when in_world
  bool in_world = false;
  std::optional<PinholeCamera> camera;  // depth images: the intrinsics
};

// InvalidArgument naming the field for undecodable or inconsistent data.
absl::StatusOr<DecodedCloud> DecodeRequestCloud(const binpick::v1::PlanPicksRequest& request);
absl::StatusOr<cv::Mat> DecodeRequestImage(const binpick::v1::Image& image);

// The cell's bin (unset when the cell has none: inner_size_m not given). InvalidArgument for a malformed X_WB.
absl::StatusOr<std::optional<CellBin>> CellBinFromProto(const binpick::v1::Cell& cell);

// The cell as the engine's pick sees it, with its calibration: the HOMOGRAPHY one for images (`image_input`),
// else the sensor-to-world one of this scan (SensorToWorldMappingForScan: `x_we` is the request's flange pose at
// capture, nullptr when it has none). Errors of malformed poses or calibrations, a missing or unexpected x_we.
absl::StatusOr<PickCell> PickCellFromProto(const binpick::v1::Cell& cell, const binpick::v1::Calibration& calibration,
                                           bool image_input, const binpick::v1::Pose* x_we = nullptr);

// X_GT and the suction cup of a gripper (the collision model is the caller's, from its cache).
absl::StatusOr<PickGripper> PickGripperFromProto(const binpick::v1::Gripper& gripper);

// The store's failed outcomes as the engine's failure memory.
std::vector<RecentFailure> RecentFailuresFromStore(const std::vector<store::PickOutcome>& outcomes);

// The engine's answer into `response` (status, frame, detections, grasps, rejections, image quality, unexplained
// points, debug picture); the header fields (part, gripper, calibration and their revisions) are the caller's.
void PickResultToProto(const PickResult& result, binpick::v1::PlanPicksResponse* response);
void StageTimingsToProto(const std::vector<PickStageTiming>& timings, binpick::v1::PlanPicksResponse* response);

}  // namespace binpick::server
