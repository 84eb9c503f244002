#include "engine/sim/bin_depth_render.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/mesh/embree_scene.h"

namespace binpick {

absl::Status RenderBinDepth(const TriangleMesh& part_mesh_O, const TriangleMesh& bin_mesh_W,
                            const std::vector<Eigen::Isometry3d>& X_WO_instances, const PinholeCamera& camera,
                            const Eigen::Isometry3d& X_WS, const SyntheticBinParams& noise, uint32_t noise_seed,
                            cv::Mat* depth_m, cv::Mat* labels) {
  std::vector<EmbreeSceneMesh> meshes = {{&bin_mesh_W, Eigen::Isometry3d::Identity(), kBinGeometryId}};
  for (size_t i = 0; i < X_WO_instances.size(); ++i) {
    meshes.push_back({&part_mesh_O, X_WO_instances[i], static_cast<int32_t>(i + 1)});
  }
  absl::StatusOr<EmbreeScene> world = EmbreeScene::Build(meshes);
  if (!world.ok()) return world.status();
  const int width = camera.width_px, height = camera.height_px;
  *depth_m = cv::Mat(height, width, CV_32FC1, cv::Scalar(0.0f));
  *labels = cv::Mat(height, width, CV_32SC1, cv::Scalar(kRenderedNoHitLabel));
  const Eigen::Matrix3f R_WS = X_WS.linear().cast<float>();
  const Eigen::Vector3f p_WS = X_WS.translation().cast<float>();
  std::mt19937 noise_rng(noise_seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Ray> rays(width);
  std::vector<RayHit> hits;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      rays[u].origin_F = p_WS;
      rays[u].direction_F = R_WS * PixelRayDirection_S(camera, u, v);
    }
    world->CastRays(rays, &hits);
    float* depth_row = depth_m->ptr<float>(v);
    int32_t* label_row = labels->ptr<int32_t>(v);
    for (int u = 0; u < width; ++u) {
      const RayHit& hit = hits[u];
      if (!hit.hit()) continue;
      label_row[u] = hit.geometry_id == kBinGeometryId ? kRenderedBinLabel : hit.geometry_id - 1;
      // Noise draws happen for every hit pixel in a fixed order, whatever the outcome: deterministic per seed.
      const double draw_grazing = unit(noise_rng);
      const double draw_random = unit(noise_rng);
      const double draw_noise = gauss(noise_rng);
      const Eigen::Vector3f direction_W = rays[u].direction_F.normalized();
      const double incidence = std::acos(std::min(1.0f, std::abs(hit.normal_F.dot(direction_W))));
      const double grazing_p = std::clamp((incidence - noise.grazing_dropout_start_rad) /
                                              (noise.grazing_dropout_full_rad - noise.grazing_dropout_start_rad),
                                          0.0, 1.0);
      if (draw_grazing < grazing_p || draw_random < noise.random_dropout_fraction) continue;
      const double z = hit.distance;
      const double sigma = noise.depth_sigma_m + noise.depth_sigma_per_m2 * z * z;
      depth_row[u] = static_cast<float>(std::max(1e-6, z + sigma * draw_noise));
    }
  }
  return absl::OkStatus();
}

}  // namespace binpick
