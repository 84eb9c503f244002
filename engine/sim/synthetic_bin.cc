#include "engine/sim/synthetic_bin.h"

#include "engine/cloud/depth_image_cloud.h"
#include "engine/common/stopwatch.h"
#include "engine/mesh/bin_mesh.h"
#include "engine/sim/bin_drop.h"
#include "engine/sim/instance_visibility.h"

namespace binpick {

Eigen::Isometry3d DefaultBinSensorPose(const Eigen::Isometry3d& X_WB, double height_m) {
  // S +Z = -Z_B (looking down), S +X = +X_B, S +Y = -Y_B: a right-handed frame.
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  X_BS.linear() << 1, 0, 0,  //
      0, -1, 0,              //
      0, 0, -1;
  X_BS.translation() = Eigen::Vector3d(0.0, 0.0, height_m);
  return X_WB * X_BS;
}

absl::StatusOr<SyntheticBinScene> MakeSyntheticBinScene(const TriangleMesh& part_mesh_O,
                                                        const SyntheticBinParams& params) {
  if (absl::Status status = ValidateSyntheticBinParams(part_mesh_O, params); !status.ok()) return status;
  SyntheticBinScene scene;
  scene.camera = params.camera;
  scene.X_WB = params.X_WB;
  scene.X_WS = params.X_WS.has_value() ? *params.X_WS : DefaultBinSensorPose(params.X_WB);
  scene.requested_instances = params.num_instances;
  const Eigen::Vector3d p_BS = scene.X_WB.inverse() * scene.X_WS.translation();
  if (!(p_BS.z() > 0.0)) {
    return absl::InvalidArgumentError("synthetic bin: the sensor must be above the bin floor (z_B > 0)");
  }

  // 1. Drop.
  const StageClock::time_point drop_start = StageClock::now();
  absl::StatusOr<std::vector<Eigen::Isometry3d>> X_WO = DropInstances(part_mesh_O, params);
  if (!X_WO.ok()) return X_WO.status();
  scene.bin_mesh_W = MakeBinMesh(params.bin_inner_size_m, params.bin_wall_thickness_m);
  scene.bin_mesh_W.Transform(scene.X_WB);
  const Eigen::Isometry3d X_SW = scene.X_WS.inverse();
  for (const Eigen::Isometry3d& X_WO_i : *X_WO) {
    SyntheticInstance instance;
    instance.X_WO = X_WO_i;
    instance.X_SO = X_SW * instance.X_WO;
    scene.instances.push_back(instance);
  }
  scene.drop_s = SecondsSince(drop_start);

  // 2. Render, then the visible fraction of every instance.
  const StageClock::time_point render_start = StageClock::now();
  if (absl::Status rendered = RenderBinDepth(part_mesh_O, scene.bin_mesh_W, *X_WO, scene.camera, scene.X_WS, params,
                                             params.seed ^ 0x5bd1e995u, &scene.depth_m, &scene.instance_id);
      !rendered.ok()) {
    return rendered;
  }
  absl::StatusOr<std::vector<InstanceVisibility>> visibility =
      MeasureInstanceVisibility(part_mesh_O, *X_WO, scene.instance_id, scene.camera, scene.X_WS);
  if (!visibility.ok()) return visibility.status();
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    scene.instances[i].visible_pixels = (*visibility)[i].visible_pixels;
    scene.instances[i].silhouette_pixels = (*visibility)[i].silhouette_pixels;
    scene.instances[i].visible_fraction = (*visibility)[i].visible_fraction;
  }
  scene.render_s = SecondsSince(render_start);
  return scene;
}

absl::StatusOr<PointCloud> SyntheticSceneCloud_S(const SyntheticBinScene& scene) {
  return DepthImageToCloud(scene.depth_m, 1.0, scene.camera);
}

}  // namespace binpick
