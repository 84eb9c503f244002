#include "engine/pick/cell_regions.h"

namespace binpick {

Eigen::AlignedBox2d PerAreaGridRectangle_W(const std::optional<CellBin>& bin,
                                           const std::vector<Eigen::Vector3d>& points_W) {
  Eigen::AlignedBox2d box;
  if (!bin) {
    for (const Eigen::Vector3d& p : points_W) box.extend(p.head<2>());
    return box;
  }
  const Eigen::Vector3d& size = bin->inner_size_m();
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d p_W =
        bin->X_WB() * Eigen::Vector3d((i & 1 ? 0.5 : -0.5) * size[0], (i & 2 ? 0.5 : -0.5) * size[1], 0.0);
    box.extend(p_W.head<2>());
  }
  return box;
}

WorkingVolume DriftWorkingVolume(const std::optional<CellBin>& bin, const Eigen::Isometry3d& X_WS) {
  WorkingVolume volume;
  if (bin) {
    const Eigen::Vector3d& size = bin->inner_size_m();
    volume.X_WB = bin->X_WB();
    volume.min_B = Eigen::Vector3d(-0.5 * size[0], -0.5 * size[1], 0.0);
    volume.max_B = Eigen::Vector3d(0.5 * size[0], 0.5 * size[1], size[2]);
  } else {
    volume.X_WB = X_WS;
    volume.min_B = Eigen::Vector3d(-0.5, -0.5, 0.0);
    volume.max_B = Eigen::Vector3d(0.5, 0.5, 1.0);
  }
  return volume;
}

}  // namespace binpick
