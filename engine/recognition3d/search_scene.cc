#include "engine/recognition3d/search_scene.h"

#include <vector>

#include "engine/cloud/scene_preparation.h"

namespace binpick {
namespace {

// Removes from cloud_S (with normals) the points within clearance_m of one of planes_S or behind it; returns how
// many. Order of the others kept.
int64_t RemoveBinSurfaces(const std::vector<Eigen::Hyperplane<double, 3>>& planes_S, double clearance_m,
                          PointCloud* cloud_S) {
  std::vector<Eigen::Hyperplane<float, 3>> planes;
  for (const auto& plane : planes_S) planes.push_back(plane.cast<float>());
  const float clearance = static_cast<float>(clearance_m);
  PointCloud& c = *cloud_S;
  size_t kept = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    bool bin = false;
    for (const auto& plane : planes) bin = bin || plane.signedDistance(c.points[i]) <= clearance;
    if (bin) continue;
    c.points[kept] = c.points[i];
    c.normals[kept] = c.normals[i];
    ++kept;
  }
  const int64_t removed = static_cast<int64_t>(c.size() - kept);
  c.points.resize(kept);
  c.normals.resize(kept);
  return removed;
}

}  // namespace

absl::StatusOr<PointCloud> PrepareSearchScene(const PartModel& model, const PointCloud& cloud_S,
                                              const DetectionParams& params, int64_t* bin_points) {
  const double D = model.diameter_m();
  ScenePreparationParams prep;
  prep.roi_S = params.roi_S;
  prep.voxel_size_m = params.sampling_step_rel > 0.0 ? params.sampling_step_rel * D : model.sampling_step_m();
  absl::StatusOr<PreparedScene> prepared = PrepareScene(cloud_S, prep);
  if (!prepared.ok()) return prepared.status();
  *bin_points = 0;
  if (!params.bin_planes_S.empty()) {
    *bin_points = RemoveBinSurfaces(params.bin_planes_S, params.bin_plane_clearance_rel * D, &prepared->cloud_S);
  }
  return std::move(prepared->cloud_S);
}

}  // namespace binpick
