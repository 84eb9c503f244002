#pragma once
// CellBin: a cell's open box bin as a 3D pick uses it: where the search looks (the ROI in S), which surfaces are
// the bin and not a part (floor and walls, left out of the search), and what the gripper must not hit (the bin
// mesh in W). Frames: B the bin (origin at the centre of the inner floor, +Z_B up, walls at x_B, y_B =
// +-inner_size / 2), W world, S sensor. Metres. Immutable value type; thread-safe.

#include <vector>

#include <Eigen/Geometry>

#include "engine/mesh/triangle_mesh.h"

namespace binpick {

class CellBin {
 public:
  // The bin at X_WB with its inner size (x, y, wall height) and wall thickness (metres).
  CellBin(const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& inner_size_m, double wall_thickness_m)
      : X_WB_(X_WB), inner_size_m_(inner_size_m), wall_thickness_m_(wall_thickness_m) {}

  // The search region in S: the axis-aligned hull of the bin's inside, from 5 mm below the floor up to half a
  // part diameter above the walls (a part on top of the pile may stick out).
  Eigen::AlignedBox3d Roi_S(const Eigen::Isometry3d& X_WS, double part_diameter_m) const;
  // The floor and the four walls as planes in S, normals into the bin (the detector's bin_planes_S).
  std::vector<Eigen::Hyperplane<double, 3>> Planes_S(const Eigen::Isometry3d& X_WS) const;
  // Floor and walls as closed boxes in W (the grasp planner's bin collision test).
  TriangleMesh Mesh_W() const;

  const Eigen::Isometry3d& X_WB() const { return X_WB_; }
  const Eigen::Vector3d& inner_size_m() const { return inner_size_m_; }
  double wall_thickness_m() const { return wall_thickness_m_; }

 private:
  Eigen::Isometry3d X_WB_;
  Eigen::Vector3d inner_size_m_;
  double wall_thickness_m_;
};

}  // namespace binpick
