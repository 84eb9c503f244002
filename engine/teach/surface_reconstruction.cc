#include "engine/teach/surface_reconstruction.h"

#include <pcl/Vertices.h>
#include <pcl/point_types.h>
#include <pcl/surface/poisson.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <memory>
#include <vector>

#include "engine/common/percentile.h"
#include "engine/mesh/embree_scene.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {
namespace {

pcl::PointCloud<pcl::PointNormal>::Ptr ToPcl(const PointCloud& cloud) {
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointNormal q;
    q.getVector3fMap() = cloud.points[i];
    q.getNormalVector3fMap() = cloud.normals[i];
    out->push_back(q);
  }
  return out;
}

// Share of the triangles near a cloud point whose face normal agrees with that point's normal (Poisson's winding
// is not documented; the points' outward normals decide).
double AgreeingShare(const TriangleMesh& mesh, const PointCloud& cloud) {
  constexpr float kNear = 0.003f;
  const PointGrid grid(&cloud.points, kNear);
  int64_t near = 0, agree = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const int32_t i = grid.Nearest(((a + b + c) / 3.0).cast<float>(), kNear);
    if (i < 0) continue;
    ++near;
    agree += (b - a).cross(c - a).dot(cloud.normals[i].cast<double>()) > 0.0 ? 1 : 0;
  }
  return near == 0 ? 1.0 : static_cast<double>(agree) / static_cast<double>(near);
}

// Distance from p to the surface along +-direction (unit), capped at max_m.
double ProbeAlong(const EmbreeScene& scene, const Eigen::Vector3f& p, const Eigen::Vector3f& direction, float max_m) {
  double best = max_m;
  for (const float sign : {1.0f, -1.0f}) {
    Ray ray;
    ray.origin_F = p;
    ray.direction_F = sign * direction;
    ray.t_far = max_m;
    const RayHit hit = scene.CastRay(ray);
    if (hit.hit()) best = std::min<double>(best, hit.distance);
  }
  return best;
}

}  // namespace

absl::StatusOr<TriangleMesh> ReconstructSurface(const PointCloud& cloud_O, const SurfaceReconstructionParams& params) {
  if (cloud_O.size() < 100 || !cloud_O.has_normals()) {
    return absl::InvalidArgumentError("surface reconstruction needs at least 100 points with normals");
  }
  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth(params.depth);
  poisson.setSamplesPerNode(params.samples_per_node);
  poisson.setPointWeight(params.point_weight);
  poisson.setThreads(1);
  poisson.setInputCloud(ToPcl(cloud_O));
  pcl::PointCloud<pcl::PointNormal> vertices;
  std::vector<pcl::Vertices> polygons;
  poisson.reconstruct(vertices, polygons);
  TriangleMesh mesh;
  for (const auto& v : vertices) mesh.vertices.push_back(v.getVector3fMap().cast<double>());
  const int32_t n = static_cast<int32_t>(mesh.vertices.size());
  for (const pcl::Vertices& poly : polygons) {
    // Poisson's polygons are triangles; a larger one is fanned.
    for (size_t k = 2; k < poly.vertices.size(); ++k) {
      const std::array<int32_t, 3> t = {static_cast<int32_t>(poly.vertices[0]), static_cast<int32_t>(poly.vertices[k - 1]),
                                        static_cast<int32_t>(poly.vertices[k])};
      if (t[0] < n && t[1] < n && t[2] < n) mesh.triangles.push_back(t);
    }
  }
  if (mesh.triangles.empty()) return absl::InternalError("Poisson reconstruction gave no triangles");
  if (AgreeingShare(mesh, cloud_O) < 0.5) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  return mesh;
}

TriangleMesh TrimToSeenSurface(const TriangleMesh& mesh_O, const PointCloud& cloud_O, double max_distance_m,
                               double* trimmed_area_share) {
  const PointGrid grid(&cloud_O.points, static_cast<float>(max_distance_m));
  TriangleMesh out;
  std::vector<int32_t> remap(mesh_O.vertices.size(), -1);
  double total = 0.0, kept = 0.0;
  for (const auto& t : mesh_O.triangles) {
    const Eigen::Vector3d a = mesh_O.vertices[t[0]], b = mesh_O.vertices[t[1]], c = mesh_O.vertices[t[2]];
    const double area = 0.5 * (b - a).cross(c - a).norm();
    total += area;
    if (grid.Nearest(((a + b + c) / 3.0).cast<float>(), static_cast<float>(max_distance_m)) < 0) continue;
    kept += area;
    std::array<int32_t, 3> u;
    for (int k = 0; k < 3; ++k) {
      if (remap[t[k]] < 0) {
        remap[t[k]] = static_cast<int32_t>(out.vertices.size());
        out.vertices.push_back(mesh_O.vertices[t[k]]);
      }
      u[k] = remap[t[k]];
    }
    out.triangles.push_back(u);
  }
  *trimmed_area_share = total > 0.0 ? 1.0 - kept / total : 0.0;
  return out;
}

absl::StatusOr<SurfaceFidelity> MeasureSurfaceFidelity(const PointCloud& cloud_O, const TriangleMesh& mesh_O,
                                                       double max_probe_m) {
  if (!cloud_O.has_normals()) return absl::InvalidArgumentError("surface fidelity needs points with normals");
  EmbreeSceneMesh m;
  m.mesh_M = &mesh_O;
  absl::StatusOr<EmbreeScene> scene = EmbreeScene::Build({m});
  if (!scene.ok()) return scene.status();
  std::vector<double> distances;
  SurfaceFidelity out;
  for (size_t i = 0; i < cloud_O.size(); ++i) {
    const double d = ProbeAlong(*scene, cloud_O.points[i], cloud_O.normals[i], static_cast<float>(max_probe_m));
    out.beyond_probe += d >= max_probe_m ? 1 : 0;
    distances.push_back(d);
  }
  out.points = static_cast<int64_t>(distances.size());
  out.median_m = Percentile(distances, 0.5);
  out.p95_m = Percentile(distances, 0.95);
  out.max_m = distances.empty() ? 0.0 : *std::max_element(distances.begin(), distances.end());
  return out;
}

}  // namespace binpick
