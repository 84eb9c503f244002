#pragma once
// The drop of the synthetic bin: N instances of one part mesh dropped one after another into the open box of
// SyntheticBinParams, non-penetrating and piled (see SyntheticBinParams for the drop model). Frames W, B, O as
// there; metres. Free function; thread-safe; deterministic for a given seed.

#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/synthetic_bin_params.h"

namespace binpick {

// The poses X_WO (W) of the parts (mesh_O in metres, closed mesh) the drop placed, in drop order (fewer than
// params.num_instances when the bin is full). InvalidArgument as ValidateSyntheticBinParams;
// MakeSyntheticBinScene(mesh, params) places its instances exactly here.
absl::StatusOr<std::vector<Eigen::Isometry3d>> DropInstances(const TriangleMesh& part_mesh_O,
                                                             const SyntheticBinParams& params);

}  // namespace binpick
