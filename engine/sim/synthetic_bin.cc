#include "engine/sim/synthetic_bin.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/cloud/depth_image_cloud.h"
#include "engine/mesh/embree_scene.h"
#include "engine/common/stopwatch.h"

namespace binpick {
namespace {

using Clock = StageClock;

constexpr int32_t kBinGeometryId = 0;  // instance i has geometry id i + 1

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

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::Quaterniond q;
  do {
    q = Eigen::Quaterniond(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
  } while (q.norm() < 1e-6);
  return q.normalized().toRotationMatrix();
}

// A resting orientation R_BO (see SyntheticBinParams::settle_tilt_max_rad): the face of the part's bounding box
// in O whose outward normal is turned to point down (-Z_B), picked with probability proportional to its area.
Eigen::Matrix3d SettledRotation(const TriangleMesh& mesh_O, double tilt_max_rad, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d size = mesh_O.Bounds().sizes();
  const double areas[3] = {size.y() * size.z(), size.x() * size.z(), size.x() * size.y()};  // faces normal to x, y, z
  double pick = unit(rng) * 2.0 * (areas[0] + areas[1] + areas[2]);
  int axis = 0, sign = 1;
  for (int face = 0; face < 6; ++face) {
    pick -= areas[face / 2];
    if (pick <= 0.0 || face == 5) {
      axis = face / 2, sign = face % 2 == 0 ? 1 : -1;
      break;
    }
  }
  const Eigen::Vector3d down_O = sign * Eigen::Vector3d::Unit(axis);  // this face's normal ends up along -Z_B
  const Eigen::Matrix3d R_rest = Eigen::Quaterniond::FromTwoVectors(down_O, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_yaw = Eigen::AngleAxisd(2.0 * M_PI * unit(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double tilt_axis_angle = 2.0 * M_PI * unit(rng);
  const Eigen::Vector3d tilt_axis(std::cos(tilt_axis_angle), std::sin(tilt_axis_angle), 0.0);
  const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(tilt_max_rad * unit(rng), tilt_axis).toRotationMatrix();
  return R_tilt * R_yaw * R_rest;
}

Eigen::AlignedBox3d TransformedBounds(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_BO) {
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh_O.vertices) box.extend(X_BO * v);
  return box;
}

struct PlacedPart {
  Eigen::Isometry3d X_BO;
  Eigen::AlignedBox3d bounds_B;
};

// A placed part as an obstacle of the contact search: the part and its geometry id in the obstacle scene.
struct Obstacle {
  const PlacedPart* part;
  int32_t geometry_id;
};

absl::Status ValidateParams(const TriangleMesh& part_mesh_O, const SyntheticBinParams& p) {
  if (part_mesh_O.triangles.empty() || part_mesh_O.vertices.empty()) {
    return absl::InvalidArgumentError("synthetic bin: the part mesh is empty");
  }
  for (const auto& v : part_mesh_O.vertices) {
    if (!v.allFinite()) return absl::InvalidArgumentError("synthetic bin: the part mesh has a non-finite vertex");
  }
  if (p.num_instances < 0 || p.num_instances > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("synthetic bin: num_instances = ", p.num_instances, " must be in [0, 1000]"));
  }
  if (!p.bin_inner_size_m.allFinite() || (p.bin_inner_size_m.array() <= 0.0).any() ||
      !(p.bin_wall_thickness_m > 0.0) || !std::isfinite(p.bin_wall_thickness_m)) {
    return absl::InvalidArgumentError("synthetic bin: bin inner size and wall thickness must be positive metres");
  }
  if (!p.X_WB.matrix().allFinite() || (p.X_WS.has_value() && !p.X_WS->matrix().allFinite())) {
    return absl::InvalidArgumentError("synthetic bin: X_WB / X_WS is not finite");
  }
  if (!(p.contact_gap_m >= 0.0) || !(p.depth_sigma_m >= 0.0) || !(p.depth_sigma_per_m2 >= 0.0) ||
      !(p.random_dropout_fraction >= 0.0 && p.random_dropout_fraction <= 1.0) ||
      !(p.grazing_dropout_start_rad >= 0.0 && p.grazing_dropout_start_rad < p.grazing_dropout_full_rad) ||
      p.max_attempts_per_instance < 1 || p.candidates_per_instance < 1) {
    return absl::InvalidArgumentError(
        "synthetic bin: noise/drop parameters out of range (sigmas >= 0, dropout fraction in [0, 1], "
        "grazing start < full, attempts and candidates >= 1)");
  }
  const Eigen::Vector3d extent = part_mesh_O.Bounds().sizes();
  const double diameter = extent.norm();
  if (diameter > std::min(p.bin_inner_size_m.x(), p.bin_inner_size_m.y())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "synthetic bin: the part (bounding diagonal ", diameter, " m) does not fit the bin floor (",
        p.bin_inner_size_m.x(), " x ", p.bin_inner_size_m.y(), " m); is the mesh in millimetres?"));
  }
  return ValidatePinholeCamera(p.camera);
}

// How far the part at X_BO (bounds_B) can move straight down (-Z_B) before it touches the obstacles: downward rays
// from its surface samples against `obstacles` (the bin and other parts, in B), and upward rays from the samples
// of the obstacle parts under it against the moving part. Infinity when nothing lies below.
absl::StatusOr<double> DropDistance(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                    const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                    const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts) {
  const Eigen::Vector3d up_B = Eigen::Vector3d::UnitZ();
  double drop = std::numeric_limits<double>::infinity();
  std::vector<Ray> rays;
  rays.reserve(samples_O.size());
  for (const auto& s_O : samples_O) {
    Ray ray;
    ray.origin_F = (X_BO * s_O).cast<float>();
    ray.direction_F = (-up_B).cast<float>();
    rays.push_back(ray);
  }
  std::vector<RayHit> hits;
  obstacles.CastRays(rays, &hits);
  for (const auto& hit : hits) {
    if (hit.hit()) drop = std::min(drop, static_cast<double>(hit.distance));
  }
  absl::StatusOr<EmbreeScene> moving = EmbreeScene::Build({{&part_mesh_O, X_BO, 0}});
  if (!moving.ok()) return moving.status();
  rays.clear();
  for (const Obstacle& obstacle : obstacle_parts) {
    const Eigen::AlignedBox3d& b = obstacle.part->bounds_B;
    if (b.max().x() < bounds_B.min().x() || b.min().x() > bounds_B.max().x() || b.max().y() < bounds_B.min().y() ||
        b.min().y() > bounds_B.max().y() || b.min().z() > bounds_B.max().z()) {
      continue;  // not under the moving part
    }
    for (const auto& s_O : samples_O) {
      Ray ray;
      ray.origin_F = (obstacle.part->X_BO * s_O).cast<float>();
      ray.direction_F = up_B.cast<float>();
      rays.push_back(ray);
    }
  }
  moving->CastRays(rays, &hits);
  for (const auto& hit : hits) {
    if (hit.hit()) drop = std::min(drop, static_cast<double>(hit.distance));
  }
  return drop;
}

// Conservative check of the sampled surfaces (edge-edge contacts the rays can miss): true when a sample of the part
// at X_BO lies inside an obstacle part or a sample of an obstacle part lies inside it. The bin is not tested: the
// callers keep the part's bounds inside the walls and above the floor.
absl::StatusOr<bool> Penetrates(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                                const Eigen::Isometry3d& X_BO, const Eigen::AlignedBox3d& bounds_B,
                                const EmbreeScene& obstacles, const std::vector<Obstacle>& obstacle_parts) {
  for (size_t k = 0; k < samples_O.size(); ++k) {
    const Eigen::Vector3f s_B = (X_BO * samples_O[k]).cast<float>();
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
    for (size_t k = 0; k < samples_O.size(); ++k) {
      const Eigen::Vector3d s_B = obstacle.part->X_BO * samples_O[k];
      if (bounds_B.contains(s_B) && moved->IsInside(s_B.cast<float>(), 0)) return true;
    }
  }
  return false;
}

// The contact-search samples of a part: the same for the drop and for settling.
std::vector<Eigen::Vector3d> ContactSamples(const TriangleMesh& part_mesh_O) {
  return SampleSurface(part_mesh_O, part_mesh_O.BoundsDiagonal() / 50.0, 20000);
}

// Centre of mass of a closed mesh of uniform density (signed tetrahedra from the origin), in the mesh's frame; the
// bounding box centre when the mesh encloses no volume.
Eigen::Vector3d CentreOfMass(const TriangleMesh& mesh) {
  double volume = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    const double v = a.dot(b.cross(c)) / 6.0;
    volume += v;
    moment += v * (a + b + c) / 4.0;
  }
  if (std::abs(volume) < 1e-15) return mesh.Bounds().center();
  return moment / volume;
}

// Where the part at X_BO touches what is under it: its samples with an obstacle at most `reach` below, and the
// samples of obstacle parts at most `reach` under it (points in B).
absl::StatusOr<std::vector<Eigen::Vector3d>> SupportPoints(const TriangleMesh& part_mesh_O,
                                                           const std::vector<Eigen::Vector3d>& samples_O,
                                                           const Eigen::Isometry3d& X_BO,
                                                           const Eigen::AlignedBox3d& bounds_B,
                                                           const EmbreeScene& obstacles,
                                                           const std::vector<Obstacle>& obstacle_parts, double reach) {
  std::vector<Eigen::Vector3d> support;
  std::vector<Ray> rays;
  for (const auto& s_O : samples_O) {
    Ray ray;
    ray.origin_F = (X_BO * s_O).cast<float>();
    ray.direction_F = -Eigen::Vector3f::UnitZ();
    ray.t_far = static_cast<float>(reach);
    rays.push_back(ray);
  }
  std::vector<RayHit> hits;
  obstacles.CastRays(rays, &hits);
  for (size_t k = 0; k < hits.size(); ++k) {
    if (hits[k].hit()) support.push_back(rays[k].origin_F.cast<double>());
  }
  absl::StatusOr<EmbreeScene> self = EmbreeScene::Build({{&part_mesh_O, X_BO, 0}});
  if (!self.ok()) return self.status();
  rays.clear();
  for (const Obstacle& obstacle : obstacle_parts) {
    const Eigen::AlignedBox3d& b = obstacle.part->bounds_B;
    if (b.max().x() < bounds_B.min().x() || b.min().x() > bounds_B.max().x() || b.max().y() < bounds_B.min().y() ||
        b.min().y() > bounds_B.max().y() || b.max().z() < bounds_B.min().z() - reach ||
        b.min().z() > bounds_B.max().z()) {
      continue;
    }
    for (const auto& s_O : samples_O) {
      Ray ray;
      ray.origin_F = (obstacle.part->X_BO * s_O).cast<float>();
      ray.direction_F = Eigen::Vector3f::UnitZ();
      ray.t_far = static_cast<float>(reach);
      rays.push_back(ray);
    }
  }
  self->CastRays(rays, &hits);
  for (size_t k = 0; k < hits.size(); ++k) {
    if (hits[k].hit()) support.push_back(rays[k].origin_F.cast<double>());
  }
  return support;
}

// The point of the support polygon (the convex hull of the support points seen from above) nearest to p_xy, and
// whether p_xy lies inside it (within `margin`). A single point or a line of support points has no inside.
struct SupportTest {
  bool inside = false;
  Eigen::Vector2d nearest = Eigen::Vector2d::Zero();
  double pivot_z = 0.0;  // height of the support point nearest to `nearest`
};
SupportTest TestSupport(const std::vector<Eigen::Vector3d>& support_B, const Eigen::Vector2d& p_xy, double margin) {
  SupportTest result;
  std::vector<cv::Point2f> points;
  for (const auto& s : support_B) points.emplace_back(static_cast<float>(s.x()), static_cast<float>(s.y()));
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  const auto nearest_on_segment = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return Eigen::Vector2d(a + t * ab);
  };
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < hull.size(); ++k) {
    const Eigen::Vector2d a(hull[k].x, hull[k].y);
    const Eigen::Vector2d b(hull[(k + 1) % hull.size()].x, hull[(k + 1) % hull.size()].y);
    const Eigen::Vector2d q = nearest_on_segment(a, b, p_xy);
    if ((q - p_xy).norm() < best) best = (q - p_xy).norm(), result.nearest = q;
  }
  result.inside = best <= margin ||
                  (hull.size() >= 3 && cv::pointPolygonTest(hull, cv::Point2f(static_cast<float>(p_xy.x()),
                                                                              static_cast<float>(p_xy.y())),
                                                            false) > 0);
  double nearest_support = std::numeric_limits<double>::infinity();
  for (const auto& s : support_B) {
    const double d = (s.head<2>() - result.nearest).norm();
    if (d < nearest_support) nearest_support = d, result.pivot_z = s.z();
  }
  return result;
}

// Sequential drop in B. Returns the placed parts in drop order.
absl::StatusOr<std::vector<PlacedPart>> DropParts(const TriangleMesh& part_mesh_O, const TriangleMesh& bin_mesh_B,
                                                  const SyntheticBinParams& p) {
  const std::vector<Eigen::Vector3d> samples_O = ContactSamples(part_mesh_O);
  const Eigen::Vector3d half_inner(0.5 * p.bin_inner_size_m.x(), 0.5 * p.bin_inner_size_m.y(), 0.0);
  const double gap = p.contact_gap_m;

  std::mt19937 rng(p.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<PlacedPart> placed;
  for (int instance = 0; instance < p.num_instances; ++instance) {
    // Static scene: bin + every placed part (id = index + 1).
    std::vector<EmbreeSceneMesh> static_meshes = {{&bin_mesh_B, Eigen::Isometry3d::Identity(), kBinGeometryId}};
    std::vector<Obstacle> obstacles;
    for (size_t i = 0; i < placed.size(); ++i) {
      static_meshes.push_back({&part_mesh_O, placed[i].X_BO, static_cast<int32_t>(i + 1)});
      obstacles.push_back({&placed[i], static_cast<int32_t>(i + 1)});
    }
    absl::StatusOr<EmbreeScene> static_scene = EmbreeScene::Build(static_meshes);
    if (!static_scene.ok()) return static_scene.status();
    double pile_top = 0.0;
    for (const auto& part : placed) pile_top = std::max(pile_top, part.bounds_B.max().z());

    // Up to candidates_per_instance valid drops are tried; the one that comes to rest lowest is kept (a greedy
    // stand-in for settling: parts fall into the gaps of the pile instead of stacking up).
    std::optional<PlacedPart> best;
    int valid_candidates = 0;
    for (int attempt = 0; attempt < p.max_attempts_per_instance && valid_candidates < p.candidates_per_instance;
         ++attempt) {
      // Random orientation, random x/y keeping the rotated bounds inside the walls, start above the pile.
      Eigen::Isometry3d X_BO = Eigen::Isometry3d::Identity();
      X_BO.linear() = p.settle_tilt_max_rad >= 0.0 ? SettledRotation(part_mesh_O, p.settle_tilt_max_rad, rng)
                                                   : RandomRotation(rng);
      const Eigen::AlignedBox3d rotated = TransformedBounds(part_mesh_O, X_BO);
      const double x_lo = -half_inner.x() - rotated.min().x() + gap, x_hi = half_inner.x() - rotated.max().x() - gap;
      const double y_lo = -half_inner.y() - rotated.min().y() + gap, y_hi = half_inner.y() - rotated.max().y() - gap;
      if (x_lo > x_hi || y_lo > y_hi) continue;  // this orientation does not fit between the walls
      const double x = x_lo + unit(rng) * (x_hi - x_lo);
      const double y = y_lo + unit(rng) * (y_hi - y_lo);
      const double z = pile_top + 2.0 * gap + 1e-3 - rotated.min().z();
      X_BO.translation() = Eigen::Vector3d(x, y, z);
      const Eigen::AlignedBox3d start_bounds = TransformedBounds(part_mesh_O, X_BO);

      // Drop distance: downward rays from the moving part's samples against the static scene, and upward rays
      // from the samples of placed parts under it against the moving part.
      absl::StatusOr<double> drop = DropDistance(part_mesh_O, samples_O, X_BO, start_bounds, *static_scene, obstacles);
      if (!drop.ok()) return drop.status();
      if (!std::isfinite(*drop)) continue;  // cannot happen above the floor; be safe
      X_BO.translation().z() -= std::max(0.0, *drop - gap);
      const Eigen::AlignedBox3d final_bounds = TransformedBounds(part_mesh_O, X_BO);
      if (final_bounds.max().z() > p.bin_inner_size_m.z()) continue;  // sticks out above the walls
      if (final_bounds.min().z() < -1e-9) continue;                  // below the floor (numerical safety)
      absl::StatusOr<bool> penetrates =
          Penetrates(part_mesh_O, samples_O, X_BO, final_bounds, *static_scene, obstacles);
      if (!penetrates.ok()) return penetrates.status();
      if (*penetrates) continue;
      ++valid_candidates;
      if (!best.has_value() || X_BO.translation().z() < best->X_BO.translation().z()) best = {X_BO, final_bounds};
    }
    if (best.has_value()) placed.push_back(*best);
  }
  return placed;
}

}  // namespace

Eigen::Isometry3d DefaultBinSensorPose(const Eigen::Isometry3d& X_WB, double height_m) {
  // S +Z = -Z_B (looking down), S +X = +X_B, S +Y = -Y_B: a right-handed frame.
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  X_BS.linear() << 1, 0, 0,  //
      0, -1, 0,              //
      0, 0, -1;
  X_BS.translation() = Eigen::Vector3d(0.0, 0.0, height_m);
  return X_WB * X_BS;
}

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
  *labels = cv::Mat(height, width, CV_32SC1, cv::Scalar(SyntheticBinScene::kNoHitLabel));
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
      // Direction (x/z, y/z, 1) in S: the hit distance is Z_S.
      rays[u].direction_F = R_WS * Eigen::Vector3f(static_cast<float>((u - camera.cx_px) / camera.fx_px),
                                                   static_cast<float>((v - camera.cy_px) / camera.fy_px), 1.0f);
    }
    world->CastRays(rays, &hits);
    float* depth_row = depth_m->ptr<float>(v);
    int32_t* label_row = labels->ptr<int32_t>(v);
    for (int u = 0; u < width; ++u) {
      const RayHit& hit = hits[u];
      if (!hit.hit()) continue;
      label_row[u] = hit.geometry_id == kBinGeometryId ? SyntheticBinScene::kBinLabel : hit.geometry_id - 1;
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

namespace {

// Lowers *part straight down by its free distance (DropDistance less the gap) when that exceeds min_drop_m; should
// the sampled contact search have missed an edge-edge contact (the penetration check says so), by half of it, a
// quarter, ... True when it moved.
absl::StatusOr<bool> LowerPart(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                               const EmbreeScene& scene, const std::vector<Obstacle>& obstacles, double gap,
                               double min_drop_m, PlacedPart* part, double* max_drop_m) {
  absl::StatusOr<double> drop = DropDistance(part_mesh_O, samples_O, part->X_BO, part->bounds_B, scene, obstacles);
  if (!drop.ok()) return drop.status();
  if (!std::isfinite(*drop) || *drop - gap <= min_drop_m) return false;  // supported (or below the floor)
  for (double fraction = 1.0; fraction >= 1.0 / 16.0; fraction *= 0.5) {
    const double lower = fraction * (*drop - gap);
    if (lower <= min_drop_m) break;
    Eigen::Isometry3d X_BO = part->X_BO;
    X_BO.translation().z() -= lower;
    const Eigen::AlignedBox3d bounds_B = TransformedBounds(part_mesh_O, X_BO);
    if (bounds_B.min().z() < -1e-9) continue;  // below the floor (numerical safety)
    absl::StatusOr<bool> penetrates = Penetrates(part_mesh_O, samples_O, X_BO, bounds_B, scene, obstacles);
    if (!penetrates.ok()) return penetrates.status();
    if (*penetrates) continue;
    *part = {X_BO, bounds_B};
    *max_drop_m = std::max(*max_drop_m, lower);
    return true;
  }
  return false;
}

// One tipping step: when the part's centre of mass, seen from above, lies outside its support polygon, the part
// turns about the horizontal axis through the nearest point of that polygon (perpendicular to the direction to the
// centre of mass), the centre of mass going down, by tip_step_rad (halved until it enters nothing and stays
// inside the walls; below 1/16 of the step it is wedged and stays). True when it turned.
absl::StatusOr<bool> TipPart(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                             const Eigen::Vector3d& com_O, const EmbreeScene& scene,
                             const std::vector<Obstacle>& obstacles, const SyntheticBinParams& bin,
                             const SettleParams& settle, PlacedPart* part) {
  const double reach = bin.contact_gap_m + settle.contact_reach_m;
  absl::StatusOr<std::vector<Eigen::Vector3d>> support =
      SupportPoints(part_mesh_O, samples_O, part->X_BO, part->bounds_B, scene, obstacles, reach);
  if (!support.ok()) return support.status();
  if (support->empty()) return false;  // touches nothing below (cannot happen after lowering); leave it
  const Eigen::Vector3d com_B = part->X_BO * com_O;
  const SupportTest test = TestSupport(*support, com_B.head<2>(), settle.stability_margin_m);
  if (test.inside) return false;  // stable
  const Eigen::Vector2d d_xy = (com_B.head<2>() - test.nearest).normalized();
  const Eigen::Vector3d axis_B = Eigen::Vector3d::UnitZ().cross(Eigen::Vector3d(d_xy.x(), d_xy.y(), 0.0));
  const Eigen::Vector3d pivot_B(test.nearest.x(), test.nearest.y(), test.pivot_z);
  const Eigen::Vector3d half_inner(0.5 * bin.bin_inner_size_m.x(), 0.5 * bin.bin_inner_size_m.y(), 0.0);
  for (double angle = settle.tip_step_rad; angle >= settle.tip_step_rad / 16.0; angle *= 0.5) {
    // Positive turn about z x d: a point at +d from the pivot goes down. Lifted by the contact gap: near the pivot
    // the turn closes the gap (between samples it could nick what the part rests on); lowering closes it again.
    const Eigen::Isometry3d turn = Eigen::Translation3d(0.0, 0.0, bin.contact_gap_m) * Eigen::Translation3d(pivot_B) *
                                   Eigen::AngleAxisd(angle, axis_B) * Eigen::Translation3d(-pivot_B);
    const Eigen::Isometry3d X_BO = turn * part->X_BO;
    const Eigen::AlignedBox3d bounds_B = TransformedBounds(part_mesh_O, X_BO);
    if (bounds_B.min().z() < -1e-9 || bounds_B.min().x() < -half_inner.x() || bounds_B.max().x() > half_inner.x() ||
        bounds_B.min().y() < -half_inner.y() || bounds_B.max().y() > half_inner.y()) {
      continue;  // into the floor or a wall: a smaller turn
    }
    absl::StatusOr<bool> penetrates = Penetrates(part_mesh_O, samples_O, X_BO, bounds_B, scene, obstacles);
    if (!penetrates.ok()) return penetrates.status();
    if (*penetrates) continue;
    *part = {X_BO, bounds_B};
    return true;
  }
  return false;
}

}  // namespace

absl::StatusOr<std::vector<Eigen::Isometry3d>> DropInstances(const TriangleMesh& part_mesh_O,
                                                             const SyntheticBinParams& params) {
  if (absl::Status status = ValidateParams(part_mesh_O, params); !status.ok()) return status;
  const TriangleMesh bin_mesh_B = MakeBinMesh(params.bin_inner_size_m, params.bin_wall_thickness_m);
  absl::StatusOr<std::vector<PlacedPart>> placed = DropParts(part_mesh_O, bin_mesh_B, params);
  if (!placed.ok()) return placed.status();
  std::vector<Eigen::Isometry3d> X_WO;
  for (const PlacedPart& part : *placed) X_WO.push_back(params.X_WB * part.X_BO);
  return X_WO;
}

absl::StatusOr<SettleResult> SettleInstances(const TriangleMesh& part_mesh_O, const SyntheticBinParams& bin,
                                             std::vector<Eigen::Isometry3d>* X_WO_instances,
                                             const SettleParams& settle) {
  if (X_WO_instances == nullptr) return absl::InvalidArgumentError("settle: X_WO_instances is null");
  if (absl::Status status = ValidateParams(part_mesh_O, bin); !status.ok()) return status;
  if (!(settle.min_drop_m >= 0.0) || settle.max_passes < 1) {
    return absl::InvalidArgumentError("settle: min_drop_m must be >= 0 and max_passes >= 1");
  }
  const Clock::time_point start = Clock::now();
  const Eigen::Isometry3d X_BW = bin.X_WB.inverse();
  std::vector<PlacedPart> parts;
  for (const Eigen::Isometry3d& X_WO : *X_WO_instances) {
    if (!X_WO.matrix().allFinite()) return absl::InvalidArgumentError("settle: an instance pose is not finite");
    const Eigen::Isometry3d X_BO = X_BW * X_WO;
    parts.push_back({X_BO, TransformedBounds(part_mesh_O, X_BO)});
  }
  const TriangleMesh bin_mesh_B = MakeBinMesh(bin.bin_inner_size_m, bin.bin_wall_thickness_m);
  const std::vector<Eigen::Vector3d> samples_O = ContactSamples(part_mesh_O);
  const double gap = bin.contact_gap_m;
  const Eigen::Vector3d com_O = CentreOfMass(part_mesh_O);
  SettleResult result;
  std::vector<bool> moved(parts.size(), false);
  for (int pass = 0; pass < settle.max_passes; ++pass) {
    ++result.passes;
    // Bottom-up: a part is lowered after the parts whose lowest point is lower (ties in index order), so what it
    // falls onto has mostly settled already; another pass catches the rest.
    std::vector<size_t> order(parts.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&parts](size_t a, size_t b) {
      return parts[a].bounds_B.min().z() < parts[b].bounds_B.min().z();
    });
    int moved_this_pass = 0;
    for (size_t i : order) {
      // Obstacles: the bin and every other part where it is now (id = index + 1).
      std::vector<EmbreeSceneMesh> meshes = {{&bin_mesh_B, Eigen::Isometry3d::Identity(), kBinGeometryId}};
      std::vector<Obstacle> obstacles;
      for (size_t j = 0; j < parts.size(); ++j) {
        if (j == i) continue;
        meshes.push_back({&part_mesh_O, parts[j].X_BO, static_cast<int32_t>(j + 1)});
        obstacles.push_back({&parts[j], static_cast<int32_t>(j + 1)});
      }
      absl::StatusOr<EmbreeScene> scene = EmbreeScene::Build(meshes);
      if (!scene.ok()) return scene.status();
      // Lowered, then (tip) turned about the edge of its support it overhangs, lowered again, ... until it rests
      // stably, cannot turn further without entering something, or max_tip_steps turns were made.
      bool moved_now = false;
      for (int step = 0;; ++step) {
        absl::StatusOr<bool> lowered = LowerPart(part_mesh_O, samples_O, *scene, obstacles, gap, settle.min_drop_m,
                                                 &parts[i], &result.max_drop_m);
        if (!lowered.ok()) return lowered.status();
        moved_now |= *lowered;
        if (!settle.tip || step >= settle.max_tip_steps) break;
        absl::StatusOr<bool> tipped = TipPart(part_mesh_O, samples_O, com_O, *scene, obstacles, bin, settle,
                                              &parts[i]);
        if (!tipped.ok()) return tipped.status();
        if (!*tipped) break;
        moved_now = true;
        ++result.tip_steps;
      }
      if (moved_now) {
        moved[i] = true;
        ++moved_this_pass;
      }
    }
    if (moved_this_pass == 0) break;
  }
  result.moved = static_cast<int>(std::count(moved.begin(), moved.end(), true));
  for (size_t i = 0; i < parts.size(); ++i) (*X_WO_instances)[i] = bin.X_WB * parts[i].X_BO;
  result.settle_s = SecondsSince(start);
  return result;
}

absl::StatusOr<SyntheticBinScene> MakeSyntheticBinScene(const TriangleMesh& part_mesh_O,
                                                        const SyntheticBinParams& params) {
  if (absl::Status status = ValidateParams(part_mesh_O, params); !status.ok()) return status;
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
  const Clock::time_point drop_start = Clock::now();
  const TriangleMesh bin_mesh_B = MakeBinMesh(params.bin_inner_size_m, params.bin_wall_thickness_m);
  absl::StatusOr<std::vector<PlacedPart>> placed = DropParts(part_mesh_O, bin_mesh_B, params);
  if (!placed.ok()) return placed.status();
  scene.bin_mesh_W = bin_mesh_B;
  scene.bin_mesh_W.Transform(scene.X_WB);
  const Eigen::Isometry3d X_SW = scene.X_WS.inverse();
  for (const PlacedPart& part : *placed) {
    SyntheticInstance instance;
    instance.X_WO = scene.X_WB * part.X_BO;
    instance.X_SO = X_SW * instance.X_WO;
    scene.instances.push_back(instance);
  }
  scene.drop_s = SecondsSince(drop_start);

  // 2. Render: one ray per pixel centre, direction (x/z, y/z, 1) in S so the hit distance is Z_S directly.
  const Clock::time_point render_start = Clock::now();
  std::vector<Eigen::Isometry3d> X_WO;
  for (const SyntheticInstance& instance : scene.instances) X_WO.push_back(instance.X_WO);
  if (absl::Status rendered = RenderBinDepth(part_mesh_O, scene.bin_mesh_W, X_WO, scene.camera, scene.X_WS, params,
                                             params.seed ^ 0x5bd1e995u, &scene.depth_m, &scene.instance_id);
      !rendered.ok()) {
    return rendered;
  }
  const PinholeCamera& camera = scene.camera;
  const int width = camera.width_px, height = camera.height_px;
  const Eigen::Matrix3f R_WS = scene.X_WS.linear().cast<float>();
  const Eigen::Vector3f p_WS = scene.X_WS.translation().cast<float>();
  auto pixel_direction_S = [&camera](int u, int v) {
    return Eigen::Vector3f(static_cast<float>((u - camera.cx_px) / camera.fx_px),
                           static_cast<float>((v - camera.cy_px) / camera.fy_px), 1.0f);
  };
  // Visible fraction: first-hit pixels over the pixels the instance covers alone (rays inside the projection of
  // its bounding box only, against a scene holding just that instance).
  std::vector<int> visible(scene.instances.size(), 0);
  for (int v = 0; v < height; ++v) {
    const int32_t* label_row = scene.instance_id.ptr<int32_t>(v);
    for (int u = 0; u < width; ++u) {
      if (label_row[u] >= 0) ++visible[label_row[u]];
    }
  }
  const Eigen::AlignedBox3d part_box_O = part_mesh_O.Bounds();
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    SyntheticInstance& instance = scene.instances[i];
    instance.visible_pixels = visible[i];
    int u_lo = 0, u_hi = width - 1, v_lo = 0, v_hi = height - 1;
    bool in_front = true;
    Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p_S = instance.X_SO * part_box_O.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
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
    absl::StatusOr<EmbreeScene> alone = EmbreeScene::Build({{&part_mesh_O, instance.X_WO, 0}});
    if (!alone.ok()) return alone.status();
    int covered = 0;
    for (int v = v_lo; v <= v_hi; ++v) {
      for (int u = u_lo; u <= u_hi; ++u) {
        Ray ray;
        ray.origin_F = p_WS;
        ray.direction_F = R_WS * pixel_direction_S(u, v);
        if (alone->Occluded(ray)) ++covered;
      }
    }
    instance.silhouette_pixels = covered;
    instance.visible_fraction = covered > 0 ? static_cast<double>(instance.visible_pixels) / covered : 0.0;
  }
  scene.render_s = SecondsSince(render_start);
  return scene;
}

absl::StatusOr<PointCloud> SyntheticSceneCloud_S(const SyntheticBinScene& scene) {
  return DepthImageToCloud(scene.depth_m, 1.0, scene.camera);
}

absl::StatusOr<std::string> EncodeDepthPng16(const cv::Mat& depth_m, double metres_per_unit) {
  if (depth_m.empty() || depth_m.type() != CV_32FC1) {
    return absl::InvalidArgumentError("depth PNG: the depth image must be a non-empty CV_32FC1 image in metres");
  }
  if (!std::isfinite(metres_per_unit) || metres_per_unit <= 0.0) {
    return absl::InvalidArgumentError("depth PNG: metres_per_unit must be positive and finite");
  }
  cv::Mat depth16(depth_m.size(), CV_16UC1, cv::Scalar(0));
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* in = depth_m.ptr<float>(v);
    uint16_t* out = depth16.ptr<uint16_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      if (!(in[u] > 0.0f)) continue;  // 0 / NaN = no return
      const double units = std::round(in[u] / metres_per_unit);
      if (!(units <= 65535.0)) {
        return absl::InvalidArgumentError(absl::StrCat("depth PNG: depth ", in[u], " m at (u=", u, ", v=", v,
                                                       ") exceeds 16 bits at ", metres_per_unit,
                                                       " m per unit; use a coarser scale"));
      }
      out[u] = static_cast<uint16_t>(std::max(1.0, units));
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", depth16, png)) return absl::InternalError("depth PNG: OpenCV could not encode the PNG");
  return std::string(png.begin(), png.end());
}

std::string DepthIntrinsicsJson(const PinholeCamera& camera, double metres_per_unit, const Eigen::Isometry3d& X_WS) {
  const Eigen::Quaterniond q(X_WS.linear());
  const Eigen::Quaterniond q_pos = q.w() < 0.0 ? Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z()) : q;
  const Eigen::Vector3d p = X_WS.translation();
  char buffer[1024];
  std::snprintf(buffer, sizeof(buffer),
                "{\n  \"width_px\": %d,\n  \"height_px\": %d,\n  \"fx_px\": %.17g,\n  \"fy_px\": %.17g,\n"
                "  \"cx_px\": %.17g,\n  \"cy_px\": %.17g,\n  \"depth_scale_m\": %.17g,\n"
                "  \"X_WS\": {\"position_m\": [%.17g, %.17g, %.17g], \"quaternion_wxyz\": [%.17g, %.17g, %.17g, "
                "%.17g]}\n}\n",
                camera.width_px, camera.height_px, camera.fx_px, camera.fy_px, camera.cx_px, camera.cy_px,
                metres_per_unit, p.x(), p.y(), p.z(), q_pos.w(), q_pos.x(), q_pos.y(), q_pos.z());
  return buffer;
}

absl::Status WriteDepthPngWithIntrinsics(const SyntheticBinScene& scene, const std::string& png_path,
                                         double metres_per_unit) {
  absl::StatusOr<std::string> png = EncodeDepthPng16(scene.depth_m, metres_per_unit);
  if (!png.ok()) return png.status();
  const size_t slash = png_path.find_last_of('/');
  const size_t dot = png_path.find_last_of('.');
  const std::string json_path =
      (dot != std::string::npos && (slash == std::string::npos || dot > slash) ? png_path.substr(0, dot) : png_path) +
      ".json";
  for (const auto& [path, bytes] : {std::pair<std::string, std::string>{png_path, *png},
                                    {json_path, DepthIntrinsicsJson(scene.camera, metres_per_unit, scene.X_WS)}}) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  }
  return absl::OkStatus();
}

}  // namespace binpick
