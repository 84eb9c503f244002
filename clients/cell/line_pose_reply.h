#pragma once
// The TCP line protocol's answer to a pose query ("POSE?"): the robot's flange pose X_WE (flange E in world W =
// robot base) as one line "<prefix> x_mm,y_mm,z_mm,<rotation>" with the rotation in the driver's convention
// (rotation_conventions.h): a_deg,b_deg,c_deg for kuka / fanuc (w,p,r) / mitsubishi, rx,ry,rz (radians) for ur,
// q1,q2,q3,q4 for abb. Parsed strictly, since the cell maps a wrist camera's cloud with it: exactly that many
// comma-separated plain decimal numbers (optional sign, digits, optional fraction, optional exponent; no "nan",
// "inf", hex or spaces inside a number), |position| <= 100 m, angles within +-720 deg (+-4 pi rad), an abb
// quaternion of norm 1 +- 1e-3, nothing after the last number but spaces. Stateless; thread-safe.

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "clients/cell/rotation_conventions.h"

namespace binpick::cell {

// X_WE from the reply line (a trailing '\r' or spaces are ignored). InvalidArgument saying what is wrong
// otherwise: another prefix, a missing or extra field, a field that is not a plain number, a value out of range.
absl::StatusOr<Eigen::Isometry3d> ParseLinePoseReply(absl::string_view line, absl::string_view prefix,
                                                     RotationConvention convention);

}  // namespace binpick::cell
