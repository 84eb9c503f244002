#include "engine/mesh/bin_mesh.h"

namespace binpick {

TriangleMesh MakeBinMesh(const Eigen::Vector3d& inner_size_m, double wall_thickness_m) {
  const double ix = inner_size_m.x(), iy = inner_size_m.y(), h = inner_size_m.z(), t = wall_thickness_m;
  TriangleMesh bin_B;
  auto add_box = [&bin_B](const Eigen::Vector3d& size, const Eigen::Vector3d& centre_B) {
    TriangleMesh box = MakeBoxMesh(size);
    box.Transform(Eigen::Isometry3d(Eigen::Translation3d(centre_B)));
    bin_B.Append(box);
  };
  add_box({ix + 2 * t, iy + 2 * t, t}, {0.0, 0.0, -0.5 * t});                 // floor, top face at z = 0
  add_box({t, iy + 2 * t, h}, {-0.5 * (ix + t), 0.0, 0.5 * h});              // -x wall (with corners)
  add_box({t, iy + 2 * t, h}, {0.5 * (ix + t), 0.0, 0.5 * h});               // +x wall
  add_box({ix, t, h}, {0.0, -0.5 * (iy + t), 0.5 * h});                      // -y wall
  add_box({ix, t, h}, {0.0, 0.5 * (iy + t), 0.5 * h});                       // +y wall
  return bin_B;
}

}  // namespace binpick
