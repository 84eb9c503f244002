#include "engine/grasp/grasp_planning_scene.h"

#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"

namespace binpick {

absl::StatusOr<GraspPlanningScene> PrepareGraspPlanningScene(const GraspPlannerInput& input,
                                                             const GraspPlannerParams& params,
                                                             StageClock::time_point start, GraspPlanStats* stats) {
  absl::StatusOr<RayCloud> cloud = RayCloud::Build(*input.cloud_W, input.p_WS, params.ray_cloud);
  if (!cloud.ok()) return cloud.status();
  stats->prepare_rays_s = SecondsSince(start);
  const StageClock::time_point labels_start = StageClock::now();
  std::vector<Eigen::Isometry3d> X_WO_all;
  for (const InstancePose& instance : input.instances) X_WO_all.push_back(instance.X_WO);
  if (absl::Status s = cloud->LabelInstances(*input.part_mesh_O, X_WO_all, params.labels); !s.ok()) return s;
  stats->filled_points = cloud->num_filled_points();
  stats->prepare_labels_s = SecondsSince(labels_start);
  const StageClock::time_point scenes_start = StageClock::now();
  std::unique_ptr<BinCollisionScene> bin;
  if (input.bin_mesh_W != nullptr) {
    absl::StatusOr<BinCollisionScene> b = BinCollisionScene::Build(*input.bin_mesh_W);
    if (!b.ok()) return b.status();
    bin = std::make_unique<BinCollisionScene>(std::move(*b));
  }
  GripperCollisionModelParams held_params;
  held_params.margin_m = params.held_part_margin_m;
  held_params.clearance_levels_m.clear();
  absl::StatusOr<GripperCollisionModel> held =
      GripperCollisionModel::Build(*input.part_mesh_O, Eigen::Isometry3d::Identity(), held_params);
  if (!held.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("PlanGrasps: the part mesh: ", held.status().message()));
  }
  stats->prepare_scenes_s = SecondsSince(scenes_start);
  stats->prepare_s = SecondsSince(start);
  return GraspPlanningScene{*std::move(cloud), std::move(bin), *std::move(held)};
}

}  // namespace binpick
