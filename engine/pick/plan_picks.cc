#include "engine/pick/plan_picks.h"

#include "absl/strings/str_cat.h"
#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/bin_pick_planner.h"
#include "engine/geometry/rigid_transform.h"

namespace binpick {

absl::Status ValidatePickOptions(const PickOptions& options) {
  if (options.max_detections < 0 || options.max_detections > kMaxPickDetections) {
    return absl::InvalidArgumentError(absl::StrCat("max_detections must be 0..", kMaxPickDetections, " (0 = ",
                                                   kDefaultBeltDetections, " for images, ", kDefaultBinDetections,
                                                   " for clouds)"));
  }
  return absl::OkStatus();
}

absl::Status ValidatePickPoses(const PickRequest& request) {
  const auto check = [](const Eigen::Isometry3d& X, const char* name) -> absl::Status {
    if (X.matrix().allFinite() && IsRotation(X.linear(), 1e-6)) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(name, " is not a rigid transform (a finite translation and an ",
                                                   "orthonormal rotation with determinant +1)"));
  };
  if (absl::Status s = check(request.gripper.X_GT, "the gripper's X_GT"); !s.ok()) return s;
  if (!request.cell) return absl::OkStatus();
  if (absl::Status s = check(request.cell->sensor_to_world.X_WS(), "the calibration's X_WS"); !s.ok()) return s;
  return request.cell->bin ? check(request.cell->bin->X_WB(), "the bin's X_WB") : absl::OkStatus();
}

absl::StatusOr<PickResult> PlanPicks(const PickRequest& request, PickStageClock* clock) {
  const bool cloud = request.scene.cloud != nullptr, image = request.scene.gray != nullptr;
  if (cloud == image) return absl::InvalidArgumentError("a pick needs exactly one of a scene cloud and an image");
  if (absl::Status s = ValidatePickOptions(request.options); !s.ok()) return s;
  if (absl::Status s = ValidatePickPoses(request); !s.ok()) return s;
  absl::StatusOr<PickResult> result = cloud ? PlanBinPicks(request, clock) : PlanBeltPicks(request, clock);
  if (result.ok()) clock->Total();
  return result;
}

}  // namespace binpick
