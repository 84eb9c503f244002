#pragma once
// The one check every robot move passes before it is sent (used by every driver's MoveL/MoveJ and by the cell loop
// for a whole pick motion before its first command): finite numbers, a proper rotation, the TCP inside the cell's
// workspace box in world W, and the approach axis (+Z_T) within the cell's tilt limit of straight down (-Z_W).
// Stateless.

#include <string>

#include <Eigen/Geometry>

#include "absl/status/status.h"

namespace binpick::cell {

// Where the TCP may go, in world W (= robot base), SI units. The defaults are the struct's only for programmatic
// use and the simulated robot: binpick-cell's configuration requires "workspace" for a real robot (ur, tcp_line).
struct MoveLimits {
  Eigen::Vector3d min_m{-1.5, -1.5, -0.5};  // corner of the box with the smallest x, y, z
  Eigen::Vector3d max_m{1.5, 1.5, 1.5};     // corner with the largest x, y, z
  double max_tilt_deg = 180.0;              // largest angle between +Z_T and -Z_W (0 = straight down; 180 = any)
};

// OK when the TCP pose X_WT may be commanded under `limits`; otherwise InvalidArgument "move refused: <what>"
// (`what_move` names the pose: "pre-grasp", "retreat", ...): a non-finite number, a rotation that is not
// orthonormal with determinant +1 (within 1e-6), the TCP outside the box, or the approach tilted beyond the limit.
absl::Status CheckMove(const Eigen::Isometry3d& X_WT, const MoveLimits& limits, const std::string& what_move = "move");

// Angle in degrees between the TCP's approach axis +Z_T and straight down -Z_W.
double ApproachTiltDeg(const Eigen::Isometry3d& X_WT);

// OK when `limits` is usable: finite, min_m < max_m on every axis, 0 < max_tilt_deg <= 180. InvalidArgument naming
// the first bad field otherwise.
absl::Status CheckMoveLimits(const MoveLimits& limits);

}  // namespace binpick::cell
