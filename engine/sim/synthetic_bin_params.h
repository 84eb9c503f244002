#pragma once
// The description of a synthetic bin scene (bin, drop, sensor, noise) shared by the drop, settling and the depth
// render, and its validation. Frames: W world; B bin (origin at the centre of the inner floor, +Z up, walls along
// +-X and +-Y), placed at X_WB; S sensor (PinholeCamera convention: +Z viewing); O part. Units SI (metres,
// radians). Value type and free function; thread-safe.

#include <cstdint>
#include <optional>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

struct SyntheticBinParams {
  uint32_t seed = 1;
  int num_instances = 10;
  // Bin: inner size (x, y, wall height) in metres, wall and floor thickness, pose of B in W.
  Eigen::Vector3d bin_inner_size_m{0.40, 0.30, 0.20};
  double bin_wall_thickness_m = 0.01;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  // Drop: random orientation (uniform on SO(3)), random x/y keeping the rotated part's bounding box inside the
  // walls, then lowered until the first contact with the floor or a placed instance (found by ray casts from dense
  // surface samples both ways, then checked by point-in-mesh tests of the samples). Parts that do not fit (would
  // stick out above the walls) are retried up to max_attempts_per_instance, then skipped. Of the first
  // candidates_per_instance valid drops the one resting lowest is kept (denser, more bin-like piles).
  // Orientation of a dropped part: uniform on SO(3) (settle_tilt_max_rad < 0, the default: the hardest case for
  // recognition, but many parts then rest in poses no real part keeps), or "settled": resting on one face of its
  // bounding box, chosen with probability proportional to the face's area (a flat part mostly lies flat), turned
  // about the vertical at random and tilted by up to settle_tilt_max_rad about a random horizontal axis.
  double settle_tilt_max_rad = -1.0;
  int max_attempts_per_instance = 12;
  int candidates_per_instance = 3;
  double contact_gap_m = 0.0005;  // clearance kept at contact (> 0 so surfaces do not coincide)
  // Sensor; X_WS unset = 1 m above the inner floor centre, looking straight down (S +X = B +X, S +Y = B -Y).
  PinholeCamera camera;  // 640 x 480 by default
  std::optional<Eigen::Isometry3d> X_WS;
  // Noise: depth sigma = depth_sigma_m + depth_sigma_per_m2 * z^2 (metres); returns at incidence angles above
  // grazing_dropout_start_rad drop out with a probability rising linearly to 1 at grazing_dropout_full_rad;
  // random_dropout_fraction of the remaining returns drop out at random. All zero = a noise-free render.
  double depth_sigma_m = 0.0005;
  double depth_sigma_per_m2 = 0.0;
  double grazing_dropout_start_rad = 1.22;  // 70 deg
  double grazing_dropout_full_rad = 1.48;   // 85 deg
  double random_dropout_fraction = 0.002;
};

// Geometry id of the bin in the simulation's Embree scenes; instance i has geometry id i + 1.
inline constexpr int32_t kBinGeometryId = 0;

// OK when the part (mesh_O in metres) and `params` describe a scene that can be built: InvalidArgument for an empty
// or non-finite mesh, a part whose bounding diagonal does not fit the bin floor, bad sizes, counts, poses, noise or
// camera parameters.
absl::Status ValidateSyntheticBinParams(const TriangleMesh& part_mesh_O, const SyntheticBinParams& params);

}  // namespace binpick
