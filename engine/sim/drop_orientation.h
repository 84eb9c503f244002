#pragma once
// Orientations of a part dropped into the bin: uniform on SO(3), or "settled" (resting on a face of its bounding
// box, see SyntheticBinParams::settle_tilt_max_rad). Rotations R_BO (part O in bin B, +Z_B up). Free functions;
// thread-safe; deterministic for a given generator state.

#include <random>

#include <Eigen/Core>

#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// A rotation uniform on SO(3) (a normalized Gaussian quaternion) drawn from `rng`.
Eigen::Matrix3d UniformRandomRotation(std::mt19937& rng);

// A resting orientation R_BO: the face of mesh_O's bounding box (in O) whose outward normal is turned to point down
// (-Z_B), picked with probability proportional to its area, then turned about the vertical at random and tilted by
// up to tilt_max_rad about a random horizontal axis. Draws from `rng`.
Eigen::Matrix3d SettledRotation(const TriangleMesh& mesh_O, double tilt_max_rad, std::mt19937& rng);

}  // namespace binpick
