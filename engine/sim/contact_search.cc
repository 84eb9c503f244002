#include "engine/sim/contact_search.h"

#include <algorithm>
#include <limits>
#include <random>

namespace binpick {
namespace {

// Surface samples of a mesh for the contact and penetration tests: all vertices, points along every edge and
// area-weighted points inside the triangles, at about `spacing` apart. Fixed seed: the same mesh always gives the
// same samples.
std::vector<Eigen::Vector3d> SampleSurface(const TriangleMesh& mesh, double spacing, size_t max_area_samples) {
  std::vector<Eigen::Vector3d> samples = mesh.vertices;
  for (const auto& t : mesh.triangles) {
    for (int e = 0; e < 3; ++e) {
      if (t[e] > t[(e + 1) % 3]) continue;  // an edge shared by two triangles is sampled once
      const Eigen::Vector3d& a = mesh.vertices[t[e]];
      const Eigen::Vector3d& b = mesh.vertices[t[(e + 1) % 3]];
      const int steps = static_cast<int>((b - a).norm() / spacing);
      for (int k = 1; k <= steps; ++k) samples.push_back(a + (b - a) * (static_cast<double>(k) / (steps + 1)));
    }
  }
  std::vector<double> cumulative_area;
  cumulative_area.reserve(mesh.triangles.size());
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    area += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
    cumulative_area.push_back(area);
  }
  const size_t count = std::min(max_area_samples, static_cast<size_t>(area / (spacing * spacing)));
  std::mt19937 rng(20240607u);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (size_t i = 0; i < count && area > 0.0; ++i) {
    const double pick = unit(rng) * area;
    const size_t ti = std::min(cumulative_area.size() - 1,
                               static_cast<size_t>(std::lower_bound(cumulative_area.begin(), cumulative_area.end(),
                                                                    pick) - cumulative_area.begin()));
    const auto& t = mesh.triangles[ti];
    double r1 = unit(rng), r2 = unit(rng);
    if (r1 + r2 > 1.0) {
      r1 = 1.0 - r1;
      r2 = 1.0 - r2;
    }
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    samples.push_back(a + r1 * (mesh.vertices[t[1]] - a) + r2 * (mesh.vertices[t[2]] - a));
  }
  return samples;
}

}  // namespace

Eigen::AlignedBox3d TransformedBounds(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_BO) {
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh_O.vertices) box.extend(X_BO * v);
  return box;
}

std::vector<Eigen::Vector3d> ContactSamples(const TriangleMesh& part_mesh_O) {
  return SampleSurface(part_mesh_O, part_mesh_O.BoundsDiagonal() / 50.0, 20000);
}

absl::Status CastVerticalContactRays(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                     const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                     const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts,
                                     double reach_m,
                                     const std::function<void(const Eigen::Vector3f& origin_B, float distance)>& on_hit) {
  const float t_far = static_cast<float>(reach_m);
  std::vector<Ray> rays;
  rays.reserve(samples_O.size());
  for (const auto& s_O : samples_O) {
    Ray ray;
    ray.origin_F = (X_BO * s_O).cast<float>();
    ray.direction_F = -Eigen::Vector3f::UnitZ();
    ray.t_far = t_far;
    rays.push_back(ray);
  }
  std::vector<RayHit> hits;
  obstacles.CastRays(rays, &hits);
  for (size_t k = 0; k < hits.size(); ++k) {
    if (hits[k].hit()) on_hit(rays[k].origin_F, hits[k].distance);
  }
  absl::StatusOr<EmbreeScene> self = EmbreeScene::Build({{&part_mesh_O, X_BO, 0}});
  if (!self.ok()) return self.status();
  rays.clear();
  for (const Obstacle& obstacle : obstacle_parts) {
    const Eigen::AlignedBox3d& b = obstacle.part->bounds_B;
    if (b.max().x() < bounds_B.min().x() || b.min().x() > bounds_B.max().x() || b.max().y() < bounds_B.min().y() ||
        b.min().y() > bounds_B.max().y() || b.max().z() < bounds_B.min().z() - reach_m ||
        b.min().z() > bounds_B.max().z()) {
      continue;  // not under the part
    }
    for (const auto& s_O : samples_O) {
      Ray ray;
      ray.origin_F = (obstacle.part->X_BO * s_O).cast<float>();
      ray.direction_F = Eigen::Vector3f::UnitZ();
      ray.t_far = t_far;
      rays.push_back(ray);
    }
  }
  self->CastRays(rays, &hits);
  for (size_t k = 0; k < hits.size(); ++k) {
    if (hits[k].hit()) on_hit(rays[k].origin_F, hits[k].distance);
  }
  return absl::OkStatus();
}

absl::StatusOr<double> DropDistance(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                    const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                    const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts) {
  double drop = std::numeric_limits<double>::infinity();
  absl::Status cast = CastVerticalContactRays(
      part_mesh_O, samples_O, X_BO, bounds_B, obstacles, obstacle_parts, std::numeric_limits<double>::infinity(),
      [&drop](const Eigen::Vector3f&, float distance) { drop = std::min(drop, static_cast<double>(distance)); });
  if (!cast.ok()) return cast;
  return drop;
}

absl::StatusOr<bool> Penetrates(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts) {
  for (const Eigen::Vector3d& s_O : samples_O) {
    const Eigen::Vector3f s_B = (X_BO * s_O).cast<float>();
    for (const Obstacle& obstacle : obstacle_parts) {
      if (obstacle.part->bounds_B.contains(s_B.cast<double>()) && obstacles.IsInside(s_B, obstacle.geometry_id)) {
        return true;
      }
    }
  }
  absl::StatusOr<EmbreeScene> moved = EmbreeScene::Build({{&part_mesh_O, X_BO, 0}});
  if (!moved.ok()) return moved.status();
  for (const Obstacle& obstacle : obstacle_parts) {
    if (!obstacle.part->bounds_B.intersects(bounds_B)) continue;
    for (const Eigen::Vector3d& s_O : samples_O) {
      const Eigen::Vector3d s_B = obstacle.part->X_BO * s_O;
      if (bounds_B.contains(s_B) && moved->IsInside(s_B.cast<float>(), 0)) return true;
    }
  }
  return false;
}

}  // namespace binpick
