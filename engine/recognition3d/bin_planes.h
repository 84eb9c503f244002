#pragma once
// BinPlanes_S: the inner surfaces of an open box bin as planes in the sensor frame, for DetectParts' bin knowledge
// (DetectionParams::bin_planes_S). Stateless; thread-safe.

#include <vector>

#include <Eigen/Geometry>

namespace binpick {

// The five inner surfaces of an open box bin (floor z_B = 0 and the walls at x_B, y_B = +-inner_size / 2), normals
// into the bin, in S; X_SB: the bin frame B (origin at the floor's centre, +Z_B up) in the sensor frame S.
std::vector<Eigen::Hyperplane<double, 3>> BinPlanes_S(const Eigen::Isometry3d& X_SB, const Eigen::Vector3d& inner_size_m);

}  // namespace binpick
