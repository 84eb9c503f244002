#include "engine/pick/plan_picks.h"

#include "absl/strings/str_cat.h"
#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/bin_pick_planner.h"

namespace binpick {

absl::Status ValidatePickOptions(const PickOptions& options) {
  if (options.max_detections < 0 || options.max_detections > kMaxPickDetections) {
    return absl::InvalidArgumentError(absl::StrCat("max_detections must be 0..", kMaxPickDetections, " (0 = ",
                                                   kDefaultBeltDetections, " for images, ", kDefaultBinDetections,
                                                   " for clouds)"));
  }
  return absl::OkStatus();
}

absl::StatusOr<PickResult> PlanPicks(const PickRequest& request, PickStageClock* clock) {
  const bool cloud = request.scene.cloud != nullptr, image = request.scene.gray != nullptr;
  if (cloud == image) return absl::InvalidArgumentError("a pick needs exactly one of a scene cloud and an image");
  if (absl::Status s = ValidatePickOptions(request.options); !s.ok()) return s;
  absl::StatusOr<PickResult> result = cloud ? PlanBinPicks(request, clock) : PlanBeltPicks(request, clock);
  if (result.ok()) clock->Total();
  return result;
}

}  // namespace binpick
