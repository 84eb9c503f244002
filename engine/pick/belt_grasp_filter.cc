#include "engine/pick/belt_grasp_filter.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/geometry/angles.h"

namespace binpick {

double ApproachTiltRad(const Eigen::Isometry3d& X_WT) {
  return std::acos(std::clamp(-X_WT.rotation().col(2).z(), -1.0, 1.0));
}

BeltGraspFilterResult FilterBeltGrasps(const std::vector<GraspCandidate>& ranked,
                                       const std::vector<GraspPointModel>& grasp_points, double max_tilt_rad,
                                       const std::string& part_name, const std::vector<RecentFailure>& failures,
                                       int64_t now_us) {
  BeltGraspFilterResult out;
  for (const GraspCandidate& c : ranked) {
    const std::string& name = grasp_points[c.grasp_point].name;
    PickRejection rejection;
    rejection.detection_id = c.instance;
    rejection.grasp_point = name;
    rejection.X_WT = c.X_WT;
    const double tilt_rad = ApproachTiltRad(c.X_WT);
    if (tilt_rad > max_tilt_rad + 1e-9) {
      rejection.reason = PickRejectionReason::kTilt;
      rejection.message = absl::StrCat("grasp ", name, " of detection ", c.instance, " approaches ",
                                       tilt_rad * kRadToDeg, " deg from vertical; the cell allows ",
                                       max_tilt_rad * kRadToDeg);
      out.rejections.push_back(std::move(rejection));
      continue;
    }
    const RecentFailure* failed = FindRecentFailure(failures, part_name, name, c.X_WT.translation());
    if (failed == nullptr) {
      out.kept.push_back(c);
      continue;
    }
    rejection.reason = PickRejectionReason::kRecentlyFailed;
    rejection.message = absl::StrCat("grasp ", name, " of detection ", c.instance, " failed here ",
                                     (now_us - failed->time_us) / 1'000'000, " s ago (", failed->reason, ")");
    out.rejections.push_back(std::move(rejection));
  }
  return out;
}

}  // namespace binpick
