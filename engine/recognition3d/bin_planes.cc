#include "engine/recognition3d/bin_planes.h"

namespace binpick {

std::vector<Eigen::Hyperplane<double, 3>> BinPlanes_S(const Eigen::Isometry3d& X_SB, const Eigen::Vector3d& inner_size_m) {
  std::vector<Eigen::Hyperplane<double, 3>> planes;
  const auto add = [&](const Eigen::Vector3d& normal_B, const Eigen::Vector3d& point_B) {
    planes.emplace_back(X_SB.linear() * normal_B, X_SB * point_B);
  };
  add(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero());
  for (int axis = 0; axis < 2; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      Eigen::Vector3d point_B = Eigen::Vector3d::Zero();
      point_B[axis] = 0.5 * side * inner_size_m[axis];
      add(-side * Eigen::Vector3d::Unit(axis), point_B);
    }
  }
  return planes;
}

}  // namespace binpick
