#pragma once
// The geometry of a cell's bin: floor and walls as closed boxes, for the gripper collision test and the renderer.

#include <Eigen/Geometry>

#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// The bin (floor slab + four wall slabs, each a closed box) in B: inner floor at z = 0, walls up to
// z = inner_size.z(). Metres.
TriangleMesh MakeBinMesh(const Eigen::Vector3d& inner_size_m, double wall_thickness_m);

}  // namespace binpick
