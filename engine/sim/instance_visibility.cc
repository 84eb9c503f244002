#include "engine/sim/instance_visibility.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "engine/mesh/embree_scene.h"
#include "engine/sim/bin_depth_render.h"

namespace binpick {
namespace {

// Pixels u_lo..u_hi x v_lo..v_hi (inclusive, clipped to the image; empty when lo > hi) that hold the projection of
// box_O posed at X_SO; the whole image when a corner is not in front of the sensor.
struct PixelRange {
  int u_lo, u_hi, v_lo, v_hi;
};
PixelRange ProjectedBoxPx(const Eigen::AlignedBox3d& box_O, const Eigen::Isometry3d& X_SO,
                          const PinholeCamera& camera) {
  const int width = camera.width_px, height = camera.height_px;
  int u_lo = 0, u_hi = width - 1, v_lo = 0, v_hi = height - 1;
  bool in_front = true;
  Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p_S = X_SO * box_O.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    if (p_S.z() <= 1e-6) {
      in_front = false;
      break;
    }
    const Eigen::Vector2d uv = camera.Project(p_S);
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
  }
  if (in_front) {
    u_lo = std::max(0, static_cast<int>(std::floor(lo.x())));
    v_lo = std::max(0, static_cast<int>(std::floor(lo.y())));
    u_hi = std::min(width - 1, static_cast<int>(std::ceil(hi.x())));
    v_hi = std::min(height - 1, static_cast<int>(std::ceil(hi.y())));
  }
  return {u_lo, u_hi, v_lo, v_hi};
}

}  // namespace

absl::StatusOr<std::vector<InstanceVisibility>> MeasureInstanceVisibility(
    const TriangleMesh& part_mesh_O, const std::vector<Eigen::Isometry3d>& X_WO_instances, const cv::Mat& labels,
    const PinholeCamera& camera, const Eigen::Isometry3d& X_WS) {
  std::vector<InstanceVisibility> visibility(X_WO_instances.size());
  for (int v = 0; v < labels.rows; ++v) {
    const int32_t* label_row = labels.ptr<int32_t>(v);
    for (int u = 0; u < labels.cols; ++u) {
      if (label_row[u] >= 0) ++visibility[label_row[u]].visible_pixels;
    }
  }
  const Eigen::Matrix3f R_WS = X_WS.linear().cast<float>();
  const Eigen::Vector3f p_WS = X_WS.translation().cast<float>();
  const Eigen::Isometry3d X_SW = X_WS.inverse();
  const Eigen::AlignedBox3d part_box_O = part_mesh_O.Bounds();
  for (size_t i = 0; i < X_WO_instances.size(); ++i) {
    const PixelRange box_px = ProjectedBoxPx(part_box_O, X_SW * X_WO_instances[i], camera);
    absl::StatusOr<EmbreeScene> alone = EmbreeScene::Build({{&part_mesh_O, X_WO_instances[i], 0}});
    if (!alone.ok()) return alone.status();
    int covered = 0;
    for (int v = box_px.v_lo; v <= box_px.v_hi; ++v) {
      for (int u = box_px.u_lo; u <= box_px.u_hi; ++u) {
        Ray ray;
        ray.origin_F = p_WS;
        ray.direction_F = R_WS * PixelRayDirection_S(camera, u, v);
        if (alone->Occluded(ray)) ++covered;
      }
    }
    InstanceVisibility& instance = visibility[i];
    instance.silhouette_pixels = covered;
    instance.visible_fraction = covered > 0 ? static_cast<double>(instance.visible_pixels) / covered : 0.0;
  }
  return visibility;
}

}  // namespace binpick
