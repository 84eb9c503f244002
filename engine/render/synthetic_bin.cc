#include "engine/render/synthetic_bin.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <random>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/cloud/depth_image_cloud.h"
#include "engine/mesh/embree_scene.h"

namespace binpick {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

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

// Sequential drop in B. Returns the placed parts in drop order.
absl::StatusOr<std::vector<PlacedPart>> DropParts(const TriangleMesh& part_mesh_O, const TriangleMesh& bin_mesh_B,
                                                  const SyntheticBinParams& p) {
  const double diameter = part_mesh_O.BoundsDiagonal();
  const double spacing = diameter / 50.0;
  const std::vector<Eigen::Vector3d> samples_O = SampleSurface(part_mesh_O, spacing, 20000);
  const Eigen::Vector3d up_B = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d half_inner(0.5 * p.bin_inner_size_m.x(), 0.5 * p.bin_inner_size_m.y(), 0.0);
  const double gap = p.contact_gap_m;

  std::mt19937 rng(p.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<PlacedPart> placed;
  for (int instance = 0; instance < p.num_instances; ++instance) {
    // Static scene: bin + every placed part (id = index + 1).
    std::vector<EmbreeSceneMesh> static_meshes = {{&bin_mesh_B, Eigen::Isometry3d::Identity(), kBinGeometryId}};
    for (size_t i = 0; i < placed.size(); ++i) {
      static_meshes.push_back({&part_mesh_O, placed[i].X_BO, static_cast<int32_t>(i + 1)});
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
      static_scene->CastRays(rays, &hits);
      for (const auto& hit : hits) {
        if (hit.hit()) drop = std::min(drop, static_cast<double>(hit.distance));
      }
      absl::StatusOr<EmbreeScene> moving = EmbreeScene::Build({{&part_mesh_O, X_BO, 0}});
      if (!moving.ok()) return moving.status();
      rays.clear();
      for (const auto& part : placed) {
        const Eigen::AlignedBox3d& b = part.bounds_B;
        if (b.max().x() < start_bounds.min().x() || b.min().x() > start_bounds.max().x() ||
            b.max().y() < start_bounds.min().y() || b.min().y() > start_bounds.max().y()) {
          continue;  // not under the moving part
        }
        for (const auto& s_O : samples_O) {
          Ray ray;
          ray.origin_F = (part.X_BO * s_O).cast<float>();
          ray.direction_F = up_B.cast<float>();
          rays.push_back(ray);
        }
      }
      moving->CastRays(rays, &hits);
      for (const auto& hit : hits) {
        if (hit.hit()) drop = std::min(drop, static_cast<double>(hit.distance));
      }
      if (!std::isfinite(drop)) continue;  // cannot happen above the floor; be safe
      X_BO.translation().z() -= std::max(0.0, drop - gap);
      const Eigen::AlignedBox3d final_bounds = TransformedBounds(part_mesh_O, X_BO);
      if (final_bounds.max().z() > p.bin_inner_size_m.z()) continue;  // sticks out above the walls
      if (final_bounds.min().z() < -1e-9) continue;                  // below the floor (numerical safety)

      // Conservative check of the sampled surfaces (edge-edge contacts the rays can miss): no sample of the new
      // part inside a placed one, no sample of a placed neighbour inside the new part. The bin cannot be
      // penetrated: the bounds are kept inside the walls and above the floor.
      bool penetrates = false;
      for (size_t k = 0; k < samples_O.size() && !penetrates; ++k) {
        const Eigen::Vector3f s_B = (X_BO * samples_O[k]).cast<float>();
        for (size_t i = 0; i < placed.size() && !penetrates; ++i) {
          if (placed[i].bounds_B.contains(s_B.cast<double>())) {
            penetrates = static_scene->IsInside(s_B, static_cast<int32_t>(i + 1));
          }
        }
      }
      if (!penetrates) {
        absl::StatusOr<EmbreeScene> dropped = EmbreeScene::Build({{&part_mesh_O, X_BO, 0}});
        if (!dropped.ok()) return dropped.status();
        for (const auto& part : placed) {
          if (!part.bounds_B.intersects(final_bounds)) continue;
          for (size_t k = 0; k < samples_O.size() && !penetrates; ++k) {
            const Eigen::Vector3d s_B = part.X_BO * samples_O[k];
            if (final_bounds.contains(s_B)) penetrates = dropped->IsInside(s_B.cast<float>(), 0);
          }
          if (penetrates) break;
        }
      }
      if (penetrates) continue;
      ++valid_candidates;
      if (!best.has_value() || X_BO.translation().z() < best->X_BO.translation().z()) best = {X_BO, final_bounds};
    }
    if (best.has_value()) placed.push_back(*best);
  }
  return placed;
}

}  // namespace

TriangleMesh MakeBinMesh(const Eigen::Vector3d& inner_size_m, double wall_thickness_m) {
  const double ix = inner_size_m.x(), iy = inner_size_m.y(), h = inner_size_m.z(), t = wall_thickness_m;
  TriangleMesh bin_B;
  auto add_box = [&bin_B](const Eigen::Vector3d& size, const Eigen::Vector3d& centre_B) {
    TriangleMesh box = MakeBoxMesh(size);
    box.Transform(Eigen::Isometry3d(Eigen::Translation3d(centre_B)));
    bin_B.Append(box);
  };
  add_box({ix + 2 * t, iy + 2 * t, t}, {0.0, 0.0, -0.5 * t});                 // floor, top face at z = 0
  add_box({t, iy + 2 * t, h}, {-0.5 * (ix + t), 0.0, 0.5 * h});              // -x wall (with corners)
  add_box({t, iy + 2 * t, h}, {0.5 * (ix + t), 0.0, 0.5 * h});               // +x wall
  add_box({ix, t, h}, {0.0, -0.5 * (iy + t), 0.5 * h});                      // -y wall
  add_box({ix, t, h}, {0.0, 0.5 * (iy + t), 0.5 * h});                       // +y wall
  return bin_B;
}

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
