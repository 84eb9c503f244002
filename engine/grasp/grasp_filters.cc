#include "engine/grasp/grasp_filters.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/geometry/angles.h"

namespace binpick {

double ApproachTilt(const Eigen::Isometry3d& X_WT, const Eigen::Vector3d& down_W) {
  const Eigen::Vector3d approach_W = X_WT.linear().col(2);
  return std::acos(std::clamp(approach_W.dot(down_W), -1.0, 1.0));
}

std::optional<CandidateRejection> FilterCandidate(int rank, int planned, bool deadline_passed, double instance_score,
                                                  double tilt_rad, const GraspPlannerParams& params) {
  if (rank >= planned || deadline_passed) {
    return CandidateRejection{GraspRejection::kNotPlanned,
                              deadline_passed ? "deadline passed" : "beyond max_instances"};
  }
  if (instance_score < params.min_instance_score) {
    return CandidateRejection{GraspRejection::kLowConfidence,
                              absl::StrCat("score ", instance_score, " < ", params.min_instance_score)};
  }
  if (tilt_rad > params.max_tilt_rad + 1e-9) {
    return CandidateRejection{GraspRejection::kTilt, absl::StrCat("tilt ", tilt_rad * 180.0 / kPi, " deg > ",
                                                                  params.max_tilt_rad * 180.0 / kPi, " deg")};
  }
  return std::nullopt;
}

}  // namespace binpick
