#include "server/pick_model_cache.h"

#include <chrono>

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "server/derived_model_keys.h"
#include "server/proto_convert.h"
#include "server/resource_validation.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;

// Runs `build` (a cache miss) and logs one line: what was built, for which resource, how long it took. A test
// counts these lines (single flight: two concurrent first PlanPicks build once).
template <typename T, typename F>
absl::StatusOr<std::shared_ptr<const T>> LoggedBuild(const char* what, const std::string& name, F build) {
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<std::shared_ptr<const T>> built = build();
  spdlog::info("derived model built: {} of {} in {:.1f} ms{}{}", what, name,
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(),
               built.ok() ? "" : " (failed: ", built.ok() ? "" : built.status().ToString() + ")");
  return built;
}

absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> BuildGripperModel(const v1::Gripper& full,
                                                                       const StopCheck& stop) {
  const bool has_collision = full.has_collision_mesh() && !full.collision_mesh().data().empty();
  absl::StatusOr<TriangleMesh> mesh_M = ImportApiMesh(has_collision ? full.collision_mesh() : full.mesh(),
                                                      has_collision ? "gripper.collision_mesh" : "gripper.mesh", {}, stop);
  if (!mesh_M.ok()) return mesh_M.status();
  absl::StatusOr<Eigen::Isometry3d> X_TM = PoseFromProto(full.x_tm(), "gripper.X_TM");
  if (!X_TM.ok()) return X_TM.status();
  GripperCollisionModelParams params;
  for (const v1::ContactZone& z : full.contact_zones()) {
    params.contact_zones_B.emplace_back(Eigen::Vector3d(z.min_m(0), z.min_m(1), z.min_m(2)),
                                        Eigen::Vector3d(z.max_m(0), z.max_m(1), z.max_m(2)));
  }
  absl::StatusOr<GripperCollisionModel> built = GripperCollisionModel::Build(*mesh_M, *X_TM, params);
  if (!built.ok()) return built.status();
  return std::make_shared<const GripperCollisionModel>(std::move(*built));
}

}  // namespace

// The builds below own copies of what they use (the part, the gripper, the mesh): with a StopCheck they run on a
// thread of their own, which the call may have left.
absl::StatusOr<std::shared_ptr<const TriangleMesh>> PickModelCache::PartMesh(const v1::Part& part,
                                                                             const StopCheck& stop) {
  return part_meshes_.Get(
      MeshContentKey(part.mesh()),
      [repo = repo_, part](const StopCheck& build_stop) {
        return LoggedBuild<TriangleMesh>(
            "mesh", part.name(), [&]() -> absl::StatusOr<std::shared_ptr<const TriangleMesh>> {
              absl::StatusOr<v1::Part> full = repo->Get<v1::Part>(part.name(), part.revision(), true);
              if (!full.ok()) return full.status();
              absl::StatusOr<TriangleMesh> mesh = ImportApiMesh(full->mesh(), "part.mesh", {}, build_stop);
              if (!mesh.ok()) return mesh.status();
              return std::make_shared<const TriangleMesh>(std::move(*mesh));
            });
      },
      stop);
}

absl::StatusOr<std::shared_ptr<const PartModel>> PickModelCache::Model3d(const v1::Part& part,
                                                                       std::shared_ptr<const TriangleMesh> mesh_O,
                                                                       const StopCheck& stop) {
  return part_models_.Get(
      PartModelContentKey(part),
      [part, mesh_O = std::move(mesh_O)](const StopCheck& build_stop) {
        return LoggedBuild<PartModel>("3D model", part.name(), [&]() -> absl::StatusOr<std::shared_ptr<const PartModel>> {
          PartModelParams params;
          params.symmetry = PartSymmetryFromProto(part.symmetry());
          return PartModel::Build(*mesh_O, params, build_stop);
        });
      },
      stop);
}

absl::StatusOr<std::shared_ptr<const PlanarPartDetector>> PickModelCache::Detector2d(
    const v1::Part& part, const PlanarDetectionParams& params) {
  return detectors_.Get(part, params, [&]() { return repo_->Get<v1::Part>(part.name(), part.revision(), true); });
}

absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> PickModelCache::Gripper(const v1::Gripper& gripper,
                                                                                   const StopCheck& stop) {
  return gripper_models_.Get(
      GripperModelContentKey(gripper),
      [repo = repo_, gripper](const StopCheck& build_stop) {
        return LoggedBuild<GripperCollisionModel>(
            "collision model", gripper.name(),
            [&]() -> absl::StatusOr<std::shared_ptr<const GripperCollisionModel>> {
              absl::StatusOr<v1::Gripper> full = repo->Get<v1::Gripper>(gripper.name(), gripper.revision(), true);
              if (!full.ok()) return full.status();
              return BuildGripperModel(*full, build_stop);
            });
      },
      stop);
}

}  // namespace binpick::server
