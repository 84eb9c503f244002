#include "engine/sim/synthetic_bin_params.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "engine/cloud/depth_image_cloud.h"

namespace binpick {

absl::Status ValidateSyntheticBinParams(const TriangleMesh& part_mesh_O, const SyntheticBinParams& p) {
  if (part_mesh_O.triangles.empty() || part_mesh_O.vertices.empty()) {
    return absl::InvalidArgumentError("synthetic bin: the part mesh is empty");
  }
  for (const auto& v : part_mesh_O.vertices) {
    if (!v.allFinite()) return absl::InvalidArgumentError("synthetic bin: the part mesh has a non-finite vertex");
  }
  if (p.num_instances < 0 || p.num_instances > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("synthetic bin: num_instances = ", p.num_instances, " must be in [0, 1000]"));
  }
  if (!p.bin_inner_size_m.allFinite() || (p.bin_inner_size_m.array() <= 0.0).any() ||
      !(p.bin_wall_thickness_m > 0.0) || !std::isfinite(p.bin_wall_thickness_m)) {
    return absl::InvalidArgumentError("synthetic bin: bin inner size and wall thickness must be positive metres");
  }
  if (!p.X_WB.matrix().allFinite() || (p.X_WS.has_value() && !p.X_WS->matrix().allFinite())) {
    return absl::InvalidArgumentError("synthetic bin: X_WB / X_WS is not finite");
  }
  if (!(p.contact_gap_m >= 0.0) || !(p.depth_sigma_m >= 0.0) || !(p.depth_sigma_per_m2 >= 0.0) ||
      !(p.random_dropout_fraction >= 0.0 && p.random_dropout_fraction <= 1.0) ||
      !(p.grazing_dropout_start_rad >= 0.0 && p.grazing_dropout_start_rad < p.grazing_dropout_full_rad) ||
      p.max_attempts_per_instance < 1 || p.candidates_per_instance < 1) {
    return absl::InvalidArgumentError(
        "synthetic bin: noise/drop parameters out of range (sigmas >= 0, dropout fraction in [0, 1], "
        "grazing start < full, attempts and candidates >= 1)");
  }
  const Eigen::Vector3d extent = part_mesh_O.Bounds().sizes();
  const double diameter = extent.norm();
  if (diameter > std::min(p.bin_inner_size_m.x(), p.bin_inner_size_m.y())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "synthetic bin: the part (bounding diagonal ", diameter, " m) does not fit the bin floor (",
        p.bin_inner_size_m.x(), " x ", p.bin_inner_size_m.y(), " m); is the mesh in millimetres?"));
  }
  return ValidatePinholeCamera(p.camera);
}

}  // namespace binpick
