#pragma once
// PlanarPose: the 3D pose of a flat part found in a 2D image, lying on the calibrated plane of a belt.
// Free function; thread-safe.

#include <Eigen/Geometry>

#include "engine/calibration/homography.h"

namespace binpick {

// X_WO of a part lying on the plane z_W = plane_z_m at pose_W (position and yaw of +X_O about world +Z):
// rotated by the yaw about world Z, and turned over (180 deg about O's X) when it lies mirrored, on its other face.
Eigen::Isometry3d PlanarPose(const PlanePose2d& pose_W, double plane_z_m, bool mirrored);

}  // namespace binpick
