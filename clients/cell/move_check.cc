#include "clients/cell/move_check.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace binpick::cell {
namespace {

constexpr double kRotationTolerance = 1e-6;

std::string MillimetreText(const Eigen::Vector3d& p_m) {
  return absl::StrFormat("[%.1f, %.1f, %.1f] mm", 1e3 * p_m.x(), 1e3 * p_m.y(), 1e3 * p_m.z());
}

absl::Status Refused(const std::string& what_move, const std::string& why) {
  return absl::InvalidArgumentError(absl::StrFormat("move refused: %s %s", what_move, why));
}

}  // namespace

double ApproachTiltDeg(const Eigen::Isometry3d& X_WT) {
  const double cos_tilt = std::clamp(-X_WT.linear().col(2).z(), -1.0, 1.0);
  return std::acos(cos_tilt) * 180.0 / M_PI;
}

absl::Status CheckMove(const Eigen::Isometry3d& X_WT, const MoveLimits& limits, const std::string& what_move) {
  if (!X_WT.matrix().allFinite()) return Refused(what_move, "has a non-finite number (NaN or infinity)");
  const Eigen::Matrix3d R_WT = X_WT.linear();
  const double orthonormal_error = (R_WT.transpose() * R_WT - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthonormal_error > kRotationTolerance || R_WT.determinant() < 0) {
    return Refused(what_move, absl::StrFormat("has no proper rotation (off orthonormal by %.3g, determinant %.3g): "
                                              "the pose came from a quaternion that was not unit",
                                              orthonormal_error, R_WT.determinant()));
  }
  const Eigen::Vector3d p_WT = X_WT.translation();
  if ((p_WT.array() < limits.min_m.array()).any() || (p_WT.array() > limits.max_m.array()).any()) {
    return Refused(what_move, absl::StrFormat("at %s is outside the workspace box %s .. %s (config \"workspace\")",
                                              MillimetreText(p_WT), MillimetreText(limits.min_m),
                                              MillimetreText(limits.max_m)));
  }
  const double tilt_deg = ApproachTiltDeg(X_WT);
  if (tilt_deg > limits.max_tilt_deg + 1e-9) {
    return Refused(what_move, absl::StrFormat("approaches %.1f deg from straight down, over the tilt limit of %.1f "
                                              "deg (config \"workspace.max_tilt_deg\")",
                                              tilt_deg, limits.max_tilt_deg));
  }
  return absl::OkStatus();
}

absl::Status CheckMoveLimits(const MoveLimits& limits) {
  if (!limits.min_m.allFinite() || !limits.max_m.allFinite() || !(limits.min_m.array() < limits.max_m.array()).all()) {
    return absl::InvalidArgumentError("min_m must be below max_m on x, y and z (finite metres)");
  }
  if (!(limits.max_tilt_deg > 0 && limits.max_tilt_deg <= 180)) {
    return absl::InvalidArgumentError("max_tilt_deg must be in (0, 180]");
  }
  return absl::OkStatus();
}

}  // namespace binpick::cell
