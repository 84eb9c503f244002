#include "engine/pick/cell_bin.h"

#include "engine/mesh/bin_mesh.h"
#include "engine/recognition3d/part_detector.h"

namespace binpick {

Eigen::AlignedBox3d CellBin::Roi_S(const Eigen::Isometry3d& X_WS, double part_diameter_m) const {
  const Eigen::Isometry3d X_SB = X_WS.inverse() * X_WB_;
  const Eigen::Vector3d& size = inner_size_m_;
  Eigen::AlignedBox3d roi_S;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p_B((i & 1 ? 0.5 : -0.5) * size[0], (i & 2 ? 0.5 : -0.5) * size[1],
                              i & 4 ? size[2] + 0.5 * part_diameter_m : -0.005);
    roi_S.extend(X_SB * p_B);
  }
  return roi_S;
}

std::vector<Eigen::Hyperplane<double, 3>> CellBin::Planes_S(const Eigen::Isometry3d& X_WS) const {
  return BinPlanes_S(X_WS.inverse() * X_WB_, inner_size_m_);
}

TriangleMesh CellBin::Mesh_W() const {
  TriangleMesh mesh_W = MakeBinMesh(inner_size_m_, wall_thickness_m_);
  mesh_W.Transform(X_WB_);
  return mesh_W;
}

}  // namespace binpick
