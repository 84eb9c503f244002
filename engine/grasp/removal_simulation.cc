#include "engine/grasp/removal_simulation.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "absl/status/status.h"

namespace binpick {
namespace {

Eigen::AlignedBox3d BoxInW(const Eigen::AlignedBox3d& box_K, const Eigen::Isometry3d& X_WK) {
  Eigen::AlignedBox3d box_W;
  for (int k = 0; k < 8; ++k) box_W.extend(X_WK * box_K.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  return box_W;
}

bool SegmentHits(const EmbreeScene& scene, const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  Ray ray;
  ray.origin_F = a;
  ray.direction_F = b - a;
  ray.t_near = 0.0f;
  ray.t_far = 1.0f;
  if (ray.direction_F.squaredNorm() <= 0.0f) return false;
  return scene.Occluded(ray);
}

}  // namespace

absl::StatusOr<BinCollisionScene> BinCollisionScene::Build(const TriangleMesh& bin_mesh_W) {
  if (bin_mesh_W.triangles.empty()) return absl::InvalidArgumentError("BinCollisionScene: the bin mesh is empty");
  for (const auto& v : bin_mesh_W.vertices) {
    if (!v.allFinite()) return absl::InvalidArgumentError("BinCollisionScene: the bin mesh has a non-finite vertex");
  }
  const TriangleMesh welded = WeldMesh(bin_mesh_W);
  if (welded.triangles.empty()) return absl::InvalidArgumentError("BinCollisionScene: the bin mesh is degenerate");
  std::vector<int> component_of_triangle;
  const int n = MeshComponents(welded, &component_of_triangle);
  BinCollisionScene out;
  std::vector<TriangleMesh> parts(n);
  for (auto& part : parts) part.vertices = welded.vertices;
  out.component_bounds_W_.resize(n);
  out.component_edges_W_.resize(n);
  out.component_vertices_W_.resize(n);
  std::vector<std::set<std::pair<int32_t, int32_t>>> edges(n);
  for (size_t t = 0; t < welded.triangles.size(); ++t) {
    const int c = component_of_triangle[t];
    const auto& tri = welded.triangles[t];
    parts[c].triangles.push_back(tri);
    for (int k = 0; k < 3; ++k) {
      out.component_bounds_W_[c].extend(welded.vertices[tri[k]]);
      edges[c].emplace(std::min(tri[k], tri[(k + 1) % 3]), std::max(tri[k], tri[(k + 1) % 3]));
    }
    out.component_vertices_W_[c] = welded.vertices[tri[0]].cast<float>();
  }
  std::vector<EmbreeSceneMesh> inputs;
  for (int c = 0; c < n; ++c) {
    inputs.push_back({&parts[c], Eigen::Isometry3d::Identity(), c});
    for (const auto& [a, b] : edges[c]) {
      out.component_edges_W_[c].emplace_back(welded.vertices[a].cast<float>(), welded.vertices[b].cast<float>());
    }
  }
  absl::StatusOr<EmbreeScene> scene = EmbreeScene::Build(inputs);
  if (!scene.ok()) return scene.status();
  out.scene_W_ = std::make_unique<EmbreeScene>(std::move(*scene));
  return out;
}

bool BinCollisionScene::Intersects(const GripperCollisionModel& body, const Eigen::Isometry3d& X_WK) const {
  const Eigen::AlignedBox3d body_W = BoxInW(body.collision_bounds_B(), X_WK);
  const Eigen::Isometry3f X_WKf = X_WK.cast<float>();
  const Eigen::Isometry3f X_KW = X_WK.inverse().cast<float>();
  bool any_overlap = false;
  for (int c = 0; c < num_components(); ++c) {
    if (!component_bounds_W_[c].intersects(body_W)) continue;
    any_overlap = true;
    // Bin edges against the body's faces.
    for (const auto& [a, b] : component_edges_W_[c]) {
      if (SegmentHits(body.collision_scene_B(), X_KW * a, X_KW * b)) return true;
    }
    // The bin component inside a body component, or a body component inside the bin component.
    const Eigen::Vector3f p_K = X_KW * component_vertices_W_[c];
    for (int k = 0; k < body.num_components(); ++k) {
      if (body.collision_scene_B().IsInside(p_K, k)) return true;
    }
    for (const Eigen::Vector3f& v_K : body.component_vertices_B()) {
      if (scene_W_->IsInside(X_WKf * v_K, c)) return true;
    }
  }
  if (!any_overlap) return false;
  // Body edges against the bin's faces.
  for (const auto& [a, b] : body.edges_B()) {
    if (SegmentHits(*scene_W_, X_WKf * a, X_WKf * b)) return true;
  }
  return false;
}

std::vector<Eigen::Isometry3d> ApproachPoses(const Eigen::Isometry3d& X_WT, const RemovalSimulationParams& params) {
  std::vector<Eigen::Isometry3d> poses;
  if (!(params.step_m > 0.0) || !(params.approach_distance_m > 0.0)) return poses;
  const int steps = static_cast<int>(std::ceil(params.approach_distance_m / params.step_m - 1e-9));
  for (int k = steps; k >= 1; --k) {
    const double s = std::min(params.approach_distance_m, k * params.step_m);
    poses.push_back(X_WT * Eigen::Translation3d(0.0, 0.0, -s));
  }
  return poses;
}

std::vector<Eigen::Vector3d> RetreatOffsets_W(const Eigen::Vector3d& up_W, const RemovalSimulationParams& params) {
  std::vector<Eigen::Vector3d> offsets;
  if (!(params.step_m > 0.0) || !(params.retreat_distance_m > 0.0)) return offsets;
  const int steps = static_cast<int>(std::ceil(params.retreat_distance_m / params.step_m - 1e-9));
  for (int k = 1; k <= steps; ++k) offsets.push_back(up_W * std::min(params.retreat_distance_m, k * params.step_m));
  return offsets;
}

RemovalSimulationResult SimulateRemoval(const RemovalScene& scene, const Eigen::Isometry3d& X_WT,
                                        const Eigen::Isometry3d& X_WO, int picked_instance,
                                        const RemovalSimulationParams& params) {
  RemovalSimulationResult result;
  auto account = [&result](const CloudRayTestResult& r) {
    result.rays_cast += r.rays_cast;
    result.points_culled += r.points_culled;
  };
  CloudRayTestOptions options;
  options.measure_clearance = false;  // clearance is scored at the grasp pose; the paths only need a verdict
  options.picked_instance = picked_instance;
  options.culling = scene.culling;
  options.ignore_beyond_plane = scene.gripper_ignores_beyond_plane;
  options.plane_normal_W = scene.plane_normal_W;
  options.plane_offset_W = scene.plane_offset_W;
  // Approach: the gripper alone; the picked part's points count except inside the contact zones.
  const std::vector<Eigen::Isometry3d> approach = ApproachPoses(X_WT, params);
  for (const Eigen::Isometry3d& X_WT_approach : approach) {
    ++result.poses_tested;
    const double s = params.approach_distance_m - (X_WT_approach.translation() - X_WT.translation()).norm();
    const CloudRayTestResult r = TestBodyAgainstCloud(*scene.gripper_T, *scene.cloud, X_WT_approach, options);
    account(r);
    if (r.collides()) {
      result.failure = RemovalSimulationResult::Failure::kApproachCloud;
      result.failed_at_m = s;
      return result;
    }
    if (scene.bin != nullptr && scene.bin->Intersects(*scene.gripper_T, X_WT_approach)) {
      result.failure = RemovalSimulationResult::Failure::kApproachBin;
      result.failed_at_m = s;
      return result;
    }
  }
  // Retreat: gripper and held part lift together; none of the held part's points count any more.
  options.exclude_all_picked = true;
  for (const Eigen::Vector3d& offset_W : RetreatOffsets_W(scene.up_W, params)) {
    ++result.poses_tested;
    const Eigen::Isometry3d lift = Eigen::Isometry3d(Eigen::Translation3d(offset_W));
    const Eigen::Isometry3d X_WT_k = lift * X_WT;
    const Eigen::Isometry3d X_WO_k = lift * X_WO;
    CloudRayTestResult r = TestBodyAgainstCloud(*scene.gripper_T, *scene.cloud, X_WT_k, options);
    account(r);
    if (!r.collides() && scene.held_part_O != nullptr) {
      CloudRayTestOptions held_options = options;
      held_options.ignore_beyond_plane = false;  // the held part is below the face plane
      r = TestBodyAgainstCloud(*scene.held_part_O, *scene.cloud, X_WO_k, held_options);
      account(r);
    }
    if (r.collides()) {
      result.failure = RemovalSimulationResult::Failure::kRetreatCloud;
      result.failed_at_m = offset_W.norm();
      return result;
    }
    if (scene.bin != nullptr && (scene.bin->Intersects(*scene.gripper_T, X_WT_k) ||
                                 (scene.held_part_O != nullptr && scene.bin->Intersects(*scene.held_part_O, X_WO_k)))) {
      result.failure = RemovalSimulationResult::Failure::kRetreatBin;
      result.failed_at_m = offset_W.norm();
      return result;
    }
  }
  return result;
}

}  // namespace binpick
