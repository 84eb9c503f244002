#pragma once
// PickModelCache: the derived models PlanPicks hands the engine, built from the stored part and gripper on a miss
// and shared read-only afterwards: a part's mesh (O, metres) and voting model (3D), its planar detector (2D), a
// gripper's collision model. Keyed by content (server/derived_model_keys.h: mesh SHA-256 + what the model is built
// with, + the detector's params), never by name + revision; entries may be dropped at any time. Thread-safe.

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "binpick/v1/grippers.pb.h"
#include "binpick/v1/parts.pb.h"
#include "engine/common/stop_check.h"
#include "engine/grasp/gripper_collision_model.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition2d/planar_part_detector.h"
#include "engine/recognition3d/part_model.h"
#include "server/derived_cache.h"
#include "server/planar_detector_cache.h"
#include "server/resource_repository.h"

namespace binpick::server {

class PickModelCache {
 public:
  // `repo` is borrowed for the cache's lifetime: misses load the full resource (mesh bytes) from it.
  explicit PickModelCache(const ResourceRepository* repo) : repo_(repo) {}

  // `part` (basic view: mesh SHA-256, symmetry, template settings) keys each entry; its full resource is loaded on a
// miss.
  // `stop` (the call's deadline and cancellation, RpcRunner::StopFor): a miss of PartMesh, Model3d or Gripper is
  // built on a thread of its own and the call waits only while `stop` is OK (DerivedCache: the build goes on for
  // the cache after a deadline and stops when every waiting call was cancelled). Empty: wait as long as it takes.
  // The part's mesh in O (metres).
  absl::StatusOr<std::shared_ptr<const TriangleMesh>> PartMesh(const binpick::v1::Part& part,
                                                               const StopCheck& stop = {});
  // The part's 3D voting model, built from mesh_O (PartMesh) with the part's symmetry.
  absl::StatusOr<std::shared_ptr<const PartModel>> Model3d(const binpick::v1::Part& part,
                                                           std::shared_ptr<const TriangleMesh> mesh_O,
                                                           const StopCheck& stop = {});
  // The part's 2D detector for `params` (engine/pick/belt_pick_planner.h: PlanarDetectionParamsForPick).
  absl::StatusOr<std::shared_ptr<const PlanarPartDetector>> Detector2d(const binpick::v1::Part& part,
                                                                       const PlanarDetectionParams& params);
  // The gripper's collision model: its collision mesh (or its mesh when it has none) at X_TM, contact zones.
  absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> Gripper(const binpick::v1::Gripper& gripper,
                                                                       const StopCheck& stop = {});

  // Lookups and builds (misses) of each cache since start, for the metrics: "part_model", "part_mesh",
  // "gripper_model", "detector_2d".
  struct Counts {
    const char* cache;
    int64_t lookups, builds;
  };
  std::vector<Counts> counts() const {
    return {{"part_model", part_models_.lookups(), part_models_.builds()},
            {"part_mesh", part_meshes_.lookups(), part_meshes_.builds()},
            {"gripper_model", gripper_models_.lookups(), gripper_models_.builds()},
            {"detector_2d", detectors_.entries().lookups(), detectors_.entries().builds()}};
  }

 private:
  const ResourceRepository* repo_;
  PlanarDetectorCache detectors_;
  DerivedCache<PartModel> part_models_;
  DerivedCache<TriangleMesh> part_meshes_;
  DerivedCache<GripperCollisionModel> gripper_models_;
};

}  // namespace binpick::server
