#include "engine/sim/teach_scan_render.h"

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "engine/cloud/depth_image_cloud.h"
#include "engine/sim/bin_depth_render.h"

namespace binpick {

Eigen::Isometry3d RestOnTable(const TriangleMesh& mesh_O, const Eigen::Matrix3d& R_WO, double gap_m) {
  TriangleMesh turned = mesh_O;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = R_WO;
  turned.Transform(X_WO);
  const Eigen::AlignedBox3d box = turned.Bounds();
  X_WO.translation() = Eigen::Vector3d(-box.center().x(), -box.center().y(), gap_m - box.min().z());
  return X_WO;
}

Eigen::Isometry3d LookAtOrigin(double distance_m, double elevation_rad, double azimuth_rad) {
  const Eigen::Vector3d eye(distance_m * std::cos(elevation_rad) * std::cos(azimuth_rad),
                            distance_m * std::cos(elevation_rad) * std::sin(azimuth_rad),
                            distance_m * std::sin(elevation_rad));
  const Eigen::Vector3d z = (-eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();  // straight down
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // image down = away from the world's up
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear().col(0) = x;
  X_WS.linear().col(1) = y;
  X_WS.linear().col(2) = z;
  X_WS.translation() = eye;
  return X_WS;
}

absl::StatusOr<PointCloud> RenderTeachScan(const TriangleMesh& mesh_O, const std::vector<Eigen::Isometry3d>& X_WO_instances,
                                                const Eigen::Isometry3d& X_WS, const PinholeCamera& camera,
                                                const SyntheticBinParams& noise, uint32_t seed) {
  TriangleMesh table_W = MakeBoxMesh(Eigen::Vector3d(1.0, 1.0, 0.02));
  table_W.Transform(Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, -0.01)));
  cv::Mat depth_m, labels;
  const TriangleMesh& part = X_WO_instances.empty() ? table_W : mesh_O;
  if (absl::Status s = RenderBinDepth(part, table_W, X_WO_instances, camera, X_WS, noise, seed, &depth_m, &labels);
      !s.ok()) {
    return s;
  }
  return DepthImageToCloud(depth_m, 1.0, camera);
}

absl::StatusOr<SyntheticTeachScans> RenderTeachScans(const TriangleMesh& mesh_O, const std::vector<TeachScanView>& views,
                                                     const PinholeCamera& camera, const SyntheticBinParams& noise,
                                                     uint32_t seed, double distance_m) {
  SyntheticTeachScans out;
  for (size_t k = 0; k < views.size(); ++k) {
    const Eigen::Isometry3d X_WO = RestOnTable(mesh_O, views[k].R_WO);
    const Eigen::Isometry3d X_WS = LookAtOrigin(distance_m, views[k].elevation_rad, views[k].azimuth_rad);
    absl::StatusOr<PointCloud> cloud =
        RenderTeachScan(mesh_O, {X_WO}, X_WS, camera, noise, seed + static_cast<uint32_t>(k));
    if (!cloud.ok()) return cloud.status();
    out.clouds_S.push_back(std::move(*cloud));
    out.X_WS.push_back(X_WS);
    out.X_WO.push_back(X_WO);
  }
  return out;
}

}  // namespace binpick
