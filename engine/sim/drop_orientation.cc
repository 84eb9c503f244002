#include "engine/sim/drop_orientation.h"

#include <cmath>

#include <Eigen/Geometry>

#include "engine/geometry/angles.h"

namespace binpick {

Eigen::Matrix3d UniformRandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::Quaterniond q;
  do {
    q = Eigen::Quaterniond(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
  } while (q.norm() < 1e-6);
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d SettledRotation(const TriangleMesh& mesh_O, double tilt_max_rad, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d size = mesh_O.Bounds().sizes();
  const double areas[3] = {size.y() * size.z(), size.x() * size.z(), size.x() * size.y()};  // faces normal to x, y, z
  double pick = unit(rng) * 2.0 * (areas[0] + areas[1] + areas[2]);
  int axis = 0, sign = 1;
  for (int face = 0; face < 6; ++face) {
    pick -= areas[face / 2];
    if (pick <= 0.0 || face == 5) {
      axis = face / 2, sign = face % 2 == 0 ? 1 : -1;
      break;
    }
  }
  const Eigen::Vector3d down_O = sign * Eigen::Vector3d::Unit(axis);  // this face's normal ends up along -Z_B
  const Eigen::Matrix3d R_rest = Eigen::Quaterniond::FromTwoVectors(down_O, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_yaw = Eigen::AngleAxisd(2.0 * kPi * unit(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double tilt_axis_angle = 2.0 * kPi * unit(rng);
  const Eigen::Vector3d tilt_axis(std::cos(tilt_axis_angle), std::sin(tilt_axis_angle), 0.0);
  const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(tilt_max_rad * unit(rng), tilt_axis).toRotationMatrix();
  return R_tilt * R_yaw * R_rest;
}

}  // namespace binpick
