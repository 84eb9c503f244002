#pragma once
// Removal simulation (seed 000, section V: "removal is simulated"): the gripper approaches the grasp from a
// pre-grasp pose backed off along its approach axis (-Z_T), then retreats lifted along world "up" together with
// the held part. Every pose at `step_m` along both paths is tested against the cloud (the same ray test as the
// grasp) and against the bin mesh (walls, floor) as an Embree scene, mesh against mesh.
// Mesh-against-mesh with Embree: two closed meshes intersect iff an edge of one crosses a face of the other or
// one lies inside the other; edges are cast as segments, containment is one inside test per connected component.
// The step must stay below the smallest extent of the moving bodies along the path (documented default 5 mm).
// Ownership: BinCollisionScene owns its geometry; the free functions borrow. Thread-safety: const, concurrent.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/grasp/cloud_ray_collision.h"
#include "engine/grasp/gripper_collision_model.h"
#include "engine/mesh/embree_scene.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// The bin of the cell (walls and floor as closed boxes) in W, one geometry id per connected component.
class BinCollisionScene {
 public:
  // InvalidArgument for an empty or non-finite mesh.
  static absl::StatusOr<BinCollisionScene> Build(const TriangleMesh& bin_mesh_W);
  BinCollisionScene(BinCollisionScene&&) noexcept = default;
  BinCollisionScene& operator=(BinCollisionScene&&) noexcept = default;

  const EmbreeScene& scene_W() const { return *scene_W_; }
  int num_components() const { return static_cast<int>(component_bounds_W_.size()); }
  const Eigen::AlignedBox3d& component_bounds_W(int c) const { return component_bounds_W_[c]; }

  // True when `body` posed at X_WK (its inflated collision mesh) intersects the bin.
  bool Intersects(const GripperCollisionModel& body, const Eigen::Isometry3d& X_WK) const;

 private:
  BinCollisionScene() = default;
  std::unique_ptr<EmbreeScene> scene_W_;
  std::vector<Eigen::AlignedBox3d> component_bounds_W_;
  std::vector<std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>>> component_edges_W_;
  std::vector<Eigen::Vector3f> component_vertices_W_;
};

struct RemovalSimulationParams {
  double approach_distance_m = 0.05;  // pre-grasp pose: X_WT * translation(0, 0, -approach_distance)
  double retreat_distance_m = 0.10;   // lift along up_W after grasping
  double step_m = 0.005;              // path sampling step (> 0)
};

// What the removal is tested against. Pointers are borrowed; cloud and gripper are required, the rest optional.
struct RemovalScene {
  const GripperCollisionModel* gripper_T = nullptr;
  const GripperCollisionModel* held_part_O = nullptr;  // the picked part's collision model in O (retreat)
  const RayCloud* cloud = nullptr;
  const BinCollisionScene* bin = nullptr;
  Eigen::Vector3d up_W = Eigen::Vector3d::UnitZ();  // unit; the retreat direction
  RayCulling culling = RayCulling::kComponentBounds;
  // Suction: the gripper's tests ignore points beyond the face plane (CloudRayTestOptions::ignore_beyond_plane);
  // the held part's do not.
  bool gripper_ignores_beyond_plane = false;
  Eigen::Vector3f plane_normal_W = Eigen::Vector3f::UnitZ();
  float plane_offset_W = 0.0f;
};

struct RemovalSimulationResult {
  enum class Failure { kNone, kApproachCloud, kApproachBin, kRetreatCloud, kRetreatBin };
  Failure failure = Failure::kNone;
  double failed_at_m = 0.0;  // path distance of the first colliding pose (from the pre-grasp / from the grasp)
  int poses_tested = 0;
  int64_t rays_cast = 0;
  int64_t points_culled = 0;
  bool clear() const { return failure == Failure::kNone; }
};

// Simulates approach and retreat for the grasp X_WT of instance `picked_instance` (index in the cloud's labels)
// posed at X_WO. The grasp pose itself is not tested here (the planner tests it first).
RemovalSimulationResult SimulateRemoval(const RemovalScene& scene, const Eigen::Isometry3d& X_WT,
                                        const Eigen::Isometry3d& X_WO, int picked_instance,
                                        const RemovalSimulationParams& params = {});

// Poses sampled along the two paths (exposed for the independent check): approach poses from the pre-grasp to
// one step before the grasp, retreat offsets from one step above the grasp to the full lift.
std::vector<Eigen::Isometry3d> ApproachPoses(const Eigen::Isometry3d& X_WT, const RemovalSimulationParams& params);
std::vector<Eigen::Vector3d> RetreatOffsets_W(const Eigen::Vector3d& up_W, const RemovalSimulationParams& params);

}  // namespace binpick
