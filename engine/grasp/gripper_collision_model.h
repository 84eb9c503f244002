#pragma once
// GripperCollisionModel: the collision geometry of one moving rigid body, built once and shared read-only, in the
// body's reference frame K. For the gripper K = T (TCP): built from the gripper's collision mesh in M and X_TM, once
// per gripper revision (the server caches it). The planner builds the same model for a held part (K = O, X_KM = I).
// The accessor and parameter names below still end in _B, the letter this frame had before B became the bin's
// alone (DESIGN.md): they name frame K, and are kept so that their callers (server, benches) compile unchanged.
//
// What it holds, all in K, metres:
//  - the collision mesh inflated by `margin_m` (a safety margin covering sensor noise and ray spacing), welded,
//    as an Embree scene with one geometry id per connected component (closed components answer IsInside);
//  - optional clearance shells: the mesh inflated by margin + each clearance level, one Embree scene each, so a
//    ray test can bound how far the nearest observed surface is from the gripper;
//  - the bounds of the collision mesh and of the outermost shell, and per level (mesh, shells) the bounds of each
//    connected component (for culling rays before casting);
//  - the unique edges and one vertex per connected component (mesh-against-mesh tests with the bin);
//  - the contact zones: boxes where the gripper is meant to touch the picked part (between the fingers).
// Inflation moves every vertex so that each of its incident face planes moves out by the distance (exact for
// boxes and other polyhedra with at most three distinct face normals per vertex; least squares elsewhere, with
// the offset capped at 3x the distance at sharp tips).
// Ownership: owns copies of all geometry; move-only. Thread-safety: const methods may be called concurrently.

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/mesh/embree_scene.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

struct GripperCollisionModelParams {
  // Safety margin: the collision mesh is inflated by this much before any test (metres). It must cover the depth
  // noise of the sensor (about 3 sigma) and half the spacing of neighbouring rays at the working distance.
  double margin_m = 0.003;
  // Clearance shells beyond the margin (metres, ascending, > 0); empty = no clearance measurement.
  std::vector<double> clearance_levels_m = {0.005, 0.015};
  // Boxes in K where the body is meant to touch the picked part (e.g. the space between the fingers of a parallel
  // gripper). Points explained by the picked instance that lie inside one are not counted as collisions.
  std::vector<Eigen::AlignedBox3d> contact_zones_B;
  // Meshes whose enclosed volume is below this are refused (a gripper mesh "with no volume"), cubic metres.
  double min_volume_m3 = 1e-9;
};

class GripperCollisionModel {
 public:
  // mesh_M: the collision mesh in M (metres); X_KM: pose of M in the body frame K (X_TM for a gripper).
  // InvalidArgument for an empty or non-finite mesh, a mesh without volume (flat, or |enclosed volume| below
  // min_volume_m3), a negative margin, non-ascending or non-positive clearance levels or an empty contact zone.
  static absl::StatusOr<GripperCollisionModel> Build(const TriangleMesh& mesh_M, const Eigen::Isometry3d& X_KM,
                                                     const GripperCollisionModelParams& params = {});

  GripperCollisionModel(GripperCollisionModel&&) noexcept = default;
  GripperCollisionModel& operator=(GripperCollisionModel&&) noexcept = default;

  // The inflated collision mesh (margin applied) in K, and its scene (geometry id = connected component index).
  const TriangleMesh& collision_mesh_B() const { return collision_mesh_K_; }
  const EmbreeScene& collision_scene_B() const { return *collision_scene_K_; }
  const Eigen::AlignedBox3d& collision_bounds_B() const { return collision_bounds_K_; }
  // Clearance shells, innermost first; level(k) is the extra inflation beyond the margin (metres).
  int num_clearance_shells() const { return static_cast<int>(shell_scenes_K_.size()); }
  const EmbreeScene& clearance_shell_B(int k) const { return shell_scenes_K_[k]; }
  double clearance_level_m(int k) const { return params_.clearance_levels_m[k]; }
  // Bounds of the outermost shell (= collision bounds without shells).
  const Eigen::AlignedBox3d& outer_bounds_B() const { return outer_bounds_K_; }
  // Bounds of each connected component (index = geometry id) of the collision mesh (level 0) or of clearance
  // shell k (level k + 1): ray culling per component, so the empty space between fingers culls too.
  const std::vector<Eigen::AlignedBox3f>& component_bounds_B(int level) const { return component_bounds_K_[level]; }
  // Unique edges of the inflated collision mesh (endpoints in K) and one vertex per connected component.
  const std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>>& edges_B() const { return edges_K_; }
  const std::vector<Eigen::Vector3f>& component_vertices_B() const { return component_vertices_K_; }
  int num_components() const { return static_cast<int>(component_vertices_K_.size()); }
  // True when p_K (in K) lies in one of the contact zones.
  bool InContactZone(const Eigen::Vector3f& p_K) const;
  const GripperCollisionModelParams& params() const { return params_; }
  // Volume enclosed by the original (not inflated) mesh, cubic metres.
  double volume_m3() const { return volume_m3_; }

 private:
  GripperCollisionModel() = default;
  GripperCollisionModelParams params_;
  TriangleMesh collision_mesh_K_;
  std::vector<TriangleMesh> shell_meshes_K_;
  std::unique_ptr<EmbreeScene> collision_scene_K_;
  std::vector<EmbreeScene> shell_scenes_K_;
  Eigen::AlignedBox3d collision_bounds_K_;
  Eigen::AlignedBox3d outer_bounds_K_;
  std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> edges_K_;
  std::vector<Eigen::Vector3f> component_vertices_K_;
  std::vector<Eigen::AlignedBox3f> contact_zones_K_;
  std::vector<std::vector<Eigen::AlignedBox3f>> component_bounds_K_;  // [level][component]
  double volume_m3_ = 0.0;
};

// Welds vertices closer than `weld_m` (so triangle soups become connected meshes) and drops degenerate triangles.
TriangleMesh WeldMesh(const TriangleMesh& mesh, double weld_m = 1e-7);

// Connected components of a (welded) mesh: a component index per triangle; returns the number of components.
int MeshComponents(const TriangleMesh& mesh, std::vector<int>* component_of_triangle);

// The mesh with every vertex moved out so that its incident face planes move by distance_m (see above).
TriangleMesh InflateMesh(const TriangleMesh& welded_mesh, double distance_m);

}  // namespace binpick
