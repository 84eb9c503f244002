#include "engine/grasp/gripper_collision_model.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

int Find(std::vector<int>* parent, int i) {
  while ((*parent)[i] != i) {
    (*parent)[i] = (*parent)[(*parent)[i]];
    i = (*parent)[i];
  }
  return i;
}

// Signed volume enclosed by a closed, outward-oriented mesh (divergence theorem).
double EnclosedVolume(const TriangleMesh& mesh) {
  double six_volume = 0.0;
  for (const auto& t : mesh.triangles) {
    six_volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  }
  return six_volume / 6.0;
}

}  // namespace

TriangleMesh WeldMesh(const TriangleMesh& mesh, double weld_m) {
  TriangleMesh out;
  std::map<std::tuple<int64_t, int64_t, int64_t>, int32_t> index_of_cell;
  std::vector<int32_t> remap(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    const auto key = std::make_tuple(static_cast<int64_t>(std::llround(v.x() / weld_m)),
                                     static_cast<int64_t>(std::llround(v.y() / weld_m)),
                                     static_cast<int64_t>(std::llround(v.z() / weld_m)));
    auto [it, inserted] = index_of_cell.emplace(key, static_cast<int32_t>(out.vertices.size()));
    if (inserted) out.vertices.push_back(v);
    remap[i] = it->second;
  }
  for (const auto& t : mesh.triangles) {
    const std::array<int32_t, 3> w = {remap[t[0]], remap[t[1]], remap[t[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    out.triangles.push_back(w);
  }
  return out;
}

int MeshComponents(const TriangleMesh& mesh, std::vector<int>* component_of_triangle) {
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : mesh.triangles) {
    const int a = Find(&parent, t[0]);
    for (int k = 1; k < 3; ++k) {
      const int b = Find(&parent, t[k]);
      if (a != b) parent[b] = a;
    }
  }
  std::map<int, int> component_of_root;
  component_of_triangle->assign(mesh.triangles.size(), 0);
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const int root = Find(&parent, mesh.triangles[i][0]);
    auto [it, inserted] = component_of_root.emplace(root, static_cast<int>(component_of_root.size()));
    (*component_of_triangle)[i] = it->second;
  }
  return static_cast<int>(component_of_root.size());
}

TriangleMesh InflateMesh(const TriangleMesh& welded_mesh, double distance_m) {
  TriangleMesh out = welded_mesh;
  if (distance_m == 0.0) return out;
  std::vector<std::vector<Eigen::Vector3d>> normals_at(welded_mesh.vertices.size());
  for (const auto& t : welded_mesh.triangles) {
    const Eigen::Vector3d& a = welded_mesh.vertices[t[0]];
    const Eigen::Vector3d n = (welded_mesh.vertices[t[1]] - a).cross(welded_mesh.vertices[t[2]] - a);
    if (n.norm() <= 0.0) continue;
    const Eigen::Vector3d unit = n.normalized();
    for (int k = 0; k < 3; ++k) {
      auto& list = normals_at[t[k]];
      const bool duplicate =
          std::any_of(list.begin(), list.end(), [&](const Eigen::Vector3d& m) { return m.dot(unit) > 0.9999; });
      if (!duplicate) list.push_back(unit);
    }
  }
  for (size_t i = 0; i < out.vertices.size(); ++i) {
    const auto& list = normals_at[i];
    if (list.empty()) continue;
    // Least-squares (minimum-norm) offset x with n_k . x = distance for every distinct incident normal.
    Eigen::MatrixXd A(list.size(), 3);
    for (size_t k = 0; k < list.size(); ++k) A.row(k) = list[k].transpose();
    const Eigen::VectorXd b = Eigen::VectorXd::Constant(list.size(), distance_m);
    Eigen::Vector3d x = A.completeOrthogonalDecomposition().solve(b);
    const double cap = 3.0 * std::abs(distance_m);
    if (!x.allFinite()) x = distance_m * list.front();
    if (x.norm() > cap) x *= cap / x.norm();
    out.vertices[i] += x;
  }
  return out;
}

namespace {

// InvalidArgument for an empty or non-finite mesh, bad indices, a non-finite X_KM or bad params.
absl::Status ValidateBuildInput(const TriangleMesh& mesh_M, const Eigen::Isometry3d& X_KM,
                                const GripperCollisionModelParams& params) {
  if (mesh_M.triangles.empty() || mesh_M.vertices.empty()) {
    return absl::InvalidArgumentError("GripperCollisionModel: the collision mesh has no triangles");
  }
  for (const auto& v : mesh_M.vertices) {
    if (!v.allFinite()) return absl::InvalidArgumentError("GripperCollisionModel: the mesh has a non-finite vertex");
  }
  for (const auto& t : mesh_M.triangles) {
    for (int32_t i : t) {
      if (i < 0 || i >= static_cast<int32_t>(mesh_M.vertices.size())) {
        return absl::InvalidArgumentError(absl::StrCat("GripperCollisionModel: vertex index ", i, " out of range"));
      }
    }
  }
  if (!X_KM.matrix().allFinite()) return absl::InvalidArgumentError("GripperCollisionModel: X_KM is not finite");
  if (!(params.margin_m >= 0.0) || !std::isfinite(params.margin_m)) {
    return absl::InvalidArgumentError("GripperCollisionModel: margin_m must be finite and >= 0");
  }
  double previous = 0.0;
  for (double level : params.clearance_levels_m) {
    if (!(level > previous) || !std::isfinite(level)) {
      return absl::InvalidArgumentError(
          "GripperCollisionModel: clearance_levels_m must be finite, > 0 and strictly ascending");
    }
    previous = level;
  }
  for (const auto& zone : params.contact_zones_B) {
    if (zone.isEmpty()) return absl::InvalidArgumentError("GripperCollisionModel: a contact zone box is empty");
  }
  return absl::OkStatus();
}

// mesh_M placed in K and welded; *volume_m3 = its enclosed volume. InvalidArgument when nothing is left or it
// encloses less than min_volume_m3 (a flat mesh).
absl::StatusOr<TriangleMesh> WeldedSolidMesh_K(const TriangleMesh& mesh_M, const Eigen::Isometry3d& X_KM,
                                               double min_volume_m3, double* volume_m3) {
  TriangleMesh mesh_K = mesh_M;
  mesh_K.Transform(X_KM);
  mesh_K = WeldMesh(mesh_K);
  if (mesh_K.triangles.empty()) {
    return absl::InvalidArgumentError("GripperCollisionModel: every triangle of the mesh is degenerate");
  }
  const double volume = std::abs(EnclosedVolume(mesh_K));
  const Eigen::Vector3d extent = mesh_K.Bounds().sizes();
  if (volume < min_volume_m3 || extent.minCoeff() <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "GripperCollisionModel: the collision mesh encloses no volume (", volume * 1e9,
        " mm^3, bounds ", extent.x() * 1e3, " x ", extent.y() * 1e3, " x ", extent.z() * 1e3,
        " mm); give a closed mesh of the gripper's solid parts"));
  }
  *volume_m3 = volume;
  return mesh_K;
}

// An Embree scene of `mesh` with one sub-mesh per connected component, so the geometry id = component index.
absl::StatusOr<EmbreeScene> ComponentScene(const TriangleMesh& mesh, const std::vector<int>& component_of_triangle,
                                           int num_components) {
  std::vector<TriangleMesh> parts(num_components);
  for (auto& part : parts) part.vertices = mesh.vertices;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    parts[component_of_triangle[t]].triangles.push_back(mesh.triangles[t]);
  }
  std::vector<EmbreeSceneMesh> inputs;
  for (int c = 0; c < num_components; ++c) inputs.push_back({&parts[c], Eigen::Isometry3d::Identity(), c});
  return EmbreeScene::Build(inputs);
}

// The bounds of each connected component of `mesh`, grown by a float rounding margin (culling stays conservative).
std::vector<Eigen::AlignedBox3f> ComponentBounds(const TriangleMesh& mesh,
                                                 const std::vector<int>& component_of_triangle, int num_components) {
  std::vector<Eigen::AlignedBox3f> boxes(num_components);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int32_t v : mesh.triangles[t]) boxes[component_of_triangle[t]].extend(mesh.vertices[v].cast<float>());
  }
  for (auto& box : boxes) {
    box.min().array() -= 1e-6f;
    box.max().array() += 1e-6f;
  }
  return boxes;
}

// The unique edges of `mesh` (endpoints, ordered by vertex index pair).
std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> UniqueEdges(const TriangleMesh& mesh) {
  std::set<std::pair<int32_t, int32_t>> edges;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) edges.emplace(std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3]));
  }
  std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> out;
  for (const auto& [a, b] : edges) out.emplace_back(mesh.vertices[a].cast<float>(), mesh.vertices[b].cast<float>());
  return out;
}

// One vertex per connected component: the first vertex of its first triangle.
std::vector<Eigen::Vector3f> ComponentVertices(const TriangleMesh& mesh, const std::vector<int>& component_of_triangle,
                                               int num_components) {
  std::vector<Eigen::Vector3f> vertices(num_components, Eigen::Vector3f::Zero());
  std::vector<bool> seen(num_components, false);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int c = component_of_triangle[t];
    if (seen[c]) continue;
    seen[c] = true;
    vertices[c] = mesh.vertices[mesh.triangles[t][0]].cast<float>();
  }
  return vertices;
}

}  // namespace

absl::StatusOr<GripperCollisionModel> GripperCollisionModel::Build(const TriangleMesh& mesh_M,
                                                                   const Eigen::Isometry3d& X_KM,
                                                                   const GripperCollisionModelParams& params) {
  if (absl::Status s = ValidateBuildInput(mesh_M, X_KM, params); !s.ok()) return s;
  GripperCollisionModel model;
  model.params_ = params;
  absl::StatusOr<TriangleMesh> mesh_K = WeldedSolidMesh_K(mesh_M, X_KM, params.min_volume_m3, &model.volume_m3_);
  if (!mesh_K.ok()) return mesh_K.status();
  std::vector<int> component_of_triangle;
  const int num_components = MeshComponents(*mesh_K, &component_of_triangle);

  model.collision_mesh_K_ = InflateMesh(*mesh_K, params.margin_m);
  model.component_bounds_K_.push_back(ComponentBounds(model.collision_mesh_K_, component_of_triangle, num_components));
  absl::StatusOr<EmbreeScene> scene = ComponentScene(model.collision_mesh_K_, component_of_triangle, num_components);
  if (!scene.ok()) return scene.status();
  model.collision_scene_K_ = std::make_unique<EmbreeScene>(std::move(*scene));
  model.collision_bounds_K_ = model.collision_mesh_K_.Bounds();
  model.outer_bounds_K_ = model.collision_bounds_K_;
  for (double level : params.clearance_levels_m) {
    model.shell_meshes_K_.push_back(InflateMesh(*mesh_K, params.margin_m + level));
    const TriangleMesh& shell_K = model.shell_meshes_K_.back();
    model.component_bounds_K_.push_back(ComponentBounds(shell_K, component_of_triangle, num_components));
    absl::StatusOr<EmbreeScene> shell = ComponentScene(shell_K, component_of_triangle, num_components);
    if (!shell.ok()) return shell.status();
    model.shell_scenes_K_.push_back(std::move(*shell));
    model.outer_bounds_K_ = shell_K.Bounds();
  }
  model.edges_K_ = UniqueEdges(model.collision_mesh_K_);
  model.component_vertices_K_ = ComponentVertices(model.collision_mesh_K_, component_of_triangle, num_components);
  for (const auto& zone : params.contact_zones_B) model.contact_zones_K_.push_back(zone.cast<float>());
  return model;
}

bool GripperCollisionModel::InContactZone(const Eigen::Vector3f& p_K) const {
  for (const auto& zone : contact_zones_K_) {
    if (zone.contains(p_K)) return true;
  }
  return false;
}

}  // namespace binpick
