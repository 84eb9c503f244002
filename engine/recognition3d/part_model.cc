#include "engine/recognition3d/part_model.h"

#include <algorithm>
#include <array>
#include <functional>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"
#include "engine/geometry/angles.h"
#include "engine/recognition3d/part_symmetry.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {
namespace {


struct SurfaceSamples {
  std::vector<Eigen::Vector3f> points, normals;
};

// Per triangle corner, the normal of the smooth surface the mesh approximates: the mean of the face normals around
// that vertex that are within `crease_angle` of this face's normal, weighted by each face's angle at the vertex (so
// how a quad is split into triangles does not bias it). A tessellated curve (a cylinder,
// a scanned freeform part) gets its smooth normal back; a CAD edge sharper than the crease angle stays sharp (the
// faces across it are not averaged). crease_angle <= 0: the flat face normal.
std::vector<std::array<Eigen::Vector3f, 3>> CornerNormals(const TriangleMesh& mesh,
                                                          const std::vector<Eigen::Vector3d>& area_normals,
                                                          double crease_angle) {
  const size_t nt = mesh.triangles.size();
  std::vector<std::array<Eigen::Vector3f, 3>> out(nt);
  std::vector<Eigen::Vector3d> unit(nt);
  for (size_t t = 0; t < nt; ++t) {
    const double a = area_normals[t].norm();
    unit[t] = a > 0 ? Eigen::Vector3d(area_normals[t] / a) : Eigen::Vector3d::UnitZ();
    for (int k = 0; k < 3; ++k) out[t][k] = unit[t].cast<float>();
  }
  if (crease_angle <= 0.0) return out;
  // Faces around each vertex (CSR).
  std::vector<uint32_t> offsets(mesh.vertices.size() + 1, 0);
  for (const auto& tri : mesh.triangles) {
    for (int k = 0; k < 3; ++k) ++offsets[tri[k] + 1];
  }
  for (size_t v = 0; v < mesh.vertices.size(); ++v) offsets[v + 1] += offsets[v];
  std::vector<uint32_t> faces(offsets.back());
  std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) faces[fill[mesh.triangles[t][k]]++] = static_cast<uint32_t>(t);
  }
  const auto corner_angle = [&](uint32_t face, int32_t v) {
    const auto& tri = mesh.triangles[face];
    const int k = tri[0] == v ? 0 : tri[1] == v ? 1 : 2;
    const Eigen::Vector3d a = mesh.vertices[tri[(k + 1) % 3]] - mesh.vertices[v];
    const Eigen::Vector3d b = mesh.vertices[tri[(k + 2) % 3]] - mesh.vertices[v];
    return std::atan2(a.cross(b).norm(), a.dot(b));
  };
  const double cos_crease = std::cos(crease_angle);
  for (size_t t = 0; t < nt; ++t) {
    if (!(area_normals[t].squaredNorm() > 0)) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = mesh.triangles[t][k];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (uint32_t f = offsets[v]; f < offsets[v + 1]; ++f) {
        if (unit[faces[f]].dot(unit[t]) >= cos_crease) sum += corner_angle(faces[f], v) * unit[faces[f]];
      }
      if (sum.squaredNorm() > 0) out[t][k] = sum.normalized().cast<float>();
    }
  }
  return out;
}

// Area-weighted uniform samples of the mesh surface, normals interpolated from the corner normals (CCW = outward).
SurfaceSamples SampleSurface(const TriangleMesh& mesh, int count, uint32_t seed, double crease_angle) {
  std::vector<double> cumulative(mesh.triangles.size());
  std::vector<Eigen::Vector3d> area_normals(mesh.triangles.size());
  double total = 0.0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    area_normals[t] = 0.5 * (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    total += area_normals[t].norm();
    cumulative[t] = total;
  }
  const std::vector<std::array<Eigen::Vector3f, 3>> corner = CornerNormals(mesh, area_normals, crease_angle);
  SurfaceSamples out;
  out.points.reserve(count);
  out.normals.reserve(count);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int k = 0; k < count; ++k) {
    const double r = uni(rng) * total;
    const size_t t = std::min<size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin(),
                                      cumulative.size() - 1);
    double u = uni(rng), v = uni(rng);
    if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d p = mesh.vertices[tri[0]] + u * (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]) +
                              v * (mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    const Eigen::Vector3f n = static_cast<float>(1.0 - u - v) * corner[t][0] + static_cast<float>(u) * corner[t][1] +
                              static_cast<float>(v) * corner[t][2];
    out.points.push_back(p.cast<float>());
    out.normals.push_back(n.squaredNorm() > 1e-12f ? Eigen::Vector3f(n.normalized()) : corner[t][0]);
  }
  return out;
}

// Keeps, in a seeded random order, each sample that has no kept sample within `step` with a similar normal
// (normals differing by more than `merge_angle` keep both: thin walls and edges survive the subsampling).
// `stop`'s status when it says stop (asked every 4096 samples).
absl::Status Subsample(const SurfaceSamples& dense, float step, float merge_angle, uint32_t seed,
                       std::vector<Eigen::Vector3f>* points, std::vector<Eigen::Vector3f>* normals,
                       const StopCheck& stop) {
  std::vector<int32_t> order(dense.points.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  const PointGrid grid(&dense.points, step);
  std::vector<uint8_t> kept(dense.points.size(), 0);
  const float cos_merge = std::cos(merge_angle);
  std::vector<int32_t> near;
  for (size_t k = 0; k < order.size(); ++k) {
    if (k % 4096 == 0) {
      if (absl::Status s = CheckStop(stop); !s.ok()) return s;
    }
    const int32_t i = order[k];
    near.clear();
    grid.RadiusSearch(dense.points[i], step, &near);
    bool covered = false;
    for (const int32_t j : near) {
      if (kept[j] && dense.normals[j].dot(dense.normals[i]) >= cos_merge) {
        covered = true;
        break;
      }
    }
    if (covered) continue;
    kept[i] = 1;
    points->push_back(dense.points[i]);
    normals->push_back(dense.normals[i]);
  }
  return absl::OkStatus();
}

// The argument checks of PartModel::Build.
absl::Status ValidateBuildInput(const TriangleMesh& mesh_O, const PartModelParams& params) {
  if (mesh_O.vertices.empty() || mesh_O.triangles.empty()) {
    return absl::InvalidArgumentError("part model: the mesh is empty; give a triangle mesh of the part");
  }
  for (const auto& v : mesh_O.vertices) {
    if (!v.allFinite()) return absl::InvalidArgumentError("part model: the mesh has a non-finite vertex");
  }
  const int nv = static_cast<int>(mesh_O.vertices.size());
  for (const auto& t : mesh_O.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= nv) return absl::InvalidArgumentError("part model: a triangle index is out of range");
    }
  }
  const double area = mesh_O.SurfaceArea();
  if (!(area > 0.0)) return absl::InvalidArgumentError("part model: the mesh has zero surface area");
  if (!(params.sampling_step_rel >= 0.005 && params.sampling_step_rel <= 0.25) ||
      !(params.refine_step_rel > 0.002 && params.refine_step_rel <= params.sampling_step_rel) ||
      params.angle_bins < 4 || params.angle_bins > 90 || params.rotation_bins < 4 || params.rotation_bins > 360 ||
      params.visibility_views < 1 || params.visibility_views > 5000 ||
      !(params.crease_angle_rad >= 0.0 && params.crease_angle_rad <= kPiF) ||
      !(params.common_feature_share >= 0.0 && params.common_feature_share < 0.5)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "part model: params out of range (sampling_step_rel in [0.005, 0.25], refine_step_rel in (0.002, "
        "sampling_step_rel], angle_bins in [4, 90], rotation_bins in [4, 360], common_feature_share in [0, 0.5), crease_angle_rad in "
        "[0, pi]); "
        "got sampling_step_rel=",
        params.sampling_step_rel, " refine_step_rel=", params.refine_step_rel));
  }
  if (params.symmetry.kind == PartSymmetry::Kind::kDiscrete && params.symmetry.order < 2) {
    return absl::InvalidArgumentError("part model: a discrete symmetry needs order >= 2");
  }
  if (params.symmetry.kind != PartSymmetry::Kind::kNone &&
      (!params.symmetry.axis_O.allFinite() || params.symmetry.axis_O.norm() < 1e-9 ||
       !params.symmetry.point_O.allFinite())) {
    return absl::InvalidArgumentError("part model: the symmetry axis must be a finite non-zero vector");
  }
  return absl::OkStatus();
}

// The largest distance among the samples: exact over a strided subset of up to 3000 of them, which is within a
// fraction of the sample spacing of the true diameter.
double SampleDiameter(const std::vector<Eigen::Vector3f>& points) {
  const size_t stride = std::max<size_t>(1, points.size() / 3000);
  double best2 = 0.0;
  for (size_t i = 0; i < points.size(); i += stride) {
    for (size_t j = i + stride; j < points.size(); j += stride) {
      best2 = std::max<double>(best2, (points[i] - points[j]).squaredNorm());
    }
  }
  return std::sqrt(best2);
}

// Common feature cells: the most populated share of the used cells (flat faces put many pairs in few cells). The
// entry count of the cell at that rank, or 0 (none); counts[k + 1] holds the entries of key k.
uint32_t CommonCellMinEntries(const std::vector<uint32_t>& counts, double share) {
  std::vector<uint32_t> used;
  for (size_t k = 1; k < counts.size(); ++k) {
    if (counts[k] > 0) used.push_back(counts[k]);
  }
  const size_t rank = static_cast<size_t>(share * static_cast<double>(used.size()));
  if (used.empty() || rank == 0 || rank >= used.size()) return 0;
  std::nth_element(used.begin(), used.begin() + (rank - 1), used.end(), std::greater<uint32_t>());
  return used[rank - 1];
}

struct FeatureTable {
  std::vector<uint32_t> offsets;        // CSR over feature keys, size num_keys + 1
  std::vector<ModelPairEntry> entries;  // sorted by key
  uint32_t common_cell_min_entries = 0;
};

// Rows of the pair table between two asks of the build's StopCheck.
constexpr int kRowsPerStopCheck = 256;

// The feature table of the model's voting points (their local frames and distance bins already set): count per
// key, prefix sums, fill. All ordered pairs within the diameter. `stop`'s status when it says stop.
absl::StatusOr<FeatureTable> BuildFeatureTable(const PartModel& model, double common_feature_share,
                                               const StopCheck& stop) {
  const std::vector<Eigen::Vector3f>& points = model.points_O();
  const std::vector<Eigen::Vector3f>& normals = model.normals_O();
  const int n = static_cast<int>(points.size());
  const int na = model.angle_bins();
  const int64_t num_keys = static_cast<int64_t>(model.num_distance_bins()) * na * na * na;
  std::vector<int32_t> pair_keys(static_cast<size_t>(n) * n, -1);
  std::vector<uint32_t> counts(num_keys + 1, 0);
  for (int i = 0; i < n; ++i) {
    if (i % kRowsPerStopCheck == 0) {
      if (absl::Status s = CheckStop(stop); !s.ok()) return s;
    }
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      float f[4];
      if (!model.PairFeatureBins(points[i], normals[i], points[j], normals[j], f)) continue;
      const int64_t key = model.FeatureKey(static_cast<int>(f[0]), std::min(static_cast<int>(f[1]), na - 1),
                                           std::min(static_cast<int>(f[2]), na - 1),
                                           std::min(static_cast<int>(f[3]), na - 1));
      if (key < 0) continue;
      pair_keys[static_cast<size_t>(i) * n + j] = static_cast<int32_t>(key);
      ++counts[key + 1];
    }
  }
  FeatureTable table;
  table.common_cell_min_entries = CommonCellMinEntries(counts, common_feature_share);
  for (int64_t k = 0; k < num_keys; ++k) counts[k + 1] += counts[k];
  table.entries.resize(counts[num_keys]);
  std::vector<uint32_t> fill(counts.begin(), counts.end() - 1);
  for (int i = 0; i < n; ++i) {
    if (i % kRowsPerStopCheck == 0) {
      if (absl::Status s = CheckStop(stop); !s.ok()) return s;
    }
    for (int j = 0; j < n; ++j) {
      const int32_t key = pair_keys[static_cast<size_t>(i) * n + j];
      if (key < 0) continue;
      const Eigen::Vector3f q_L = model.X_LO(i) * points[j];
      table.entries[fill[key]++] = ModelPairEntry{static_cast<uint16_t>(i), 0, PairAngle(q_L)};
    }
  }
  table.offsets = std::move(counts);
  return table;
}

// An orthographic z-buffer over the part along one view direction u (unit, O, from the part toward the sensor):
// square cells of `cell` in the plane normal to u, `n` x `n` of them centred on the part's centre c.
struct ViewGrid {
  Eigen::Vector3f c, u, e1, e2;
  float cell, half;
  int n;
  void CellOf(const Eigen::Vector3f& p, int* ix, int* iy) const {
    const Eigen::Vector3f q = p - c;
    *ix = std::clamp(static_cast<int>((q.dot(e1) + half) / cell), 0, n - 1);
    *iy = std::clamp(static_cast<int>((q.dot(e2) + half) / cell), 0, n - 1);
  }
  float Depth(const Eigen::Vector3f& p) const { return -u.dot(p - c); }  // grows away from the sensor
};

// Sets the bit of every refine point visible in view `grid`: it faces the view and lies within its own surface's
// depth spread of the cell's front-most dense sample. *zbuf: n * n scratch.
void MarkVisible(const PartModel& model, const std::vector<Eigen::Vector3f>& dense_O, const ViewGrid& grid,
                 std::vector<float>* zbuf, uint64_t* bits) {
  std::fill(zbuf->begin(), zbuf->end(), std::numeric_limits<float>::infinity());
  for (const auto& p : dense_O) {
    int ix, iy;
    grid.CellOf(p, &ix, &iy);
    float& zb = (*zbuf)[static_cast<size_t>(iy) * grid.n + ix];
    zb = std::min(zb, grid.Depth(p));
  }
  const int nr = static_cast<int>(model.refine_points_O().size());
  for (int k = 0; k < nr; ++k) {
    const float facing = model.refine_normals_O()[k].dot(grid.u);
    if (facing < 0.1f) continue;
    const Eigen::Vector3f& p = model.refine_points_O()[k];
    int ix, iy;
    grid.CellOf(p, &ix, &iy);
    const float tan_theta = std::sqrt(std::max(0.0f, 1.0f - facing * facing)) / facing;
    const float tol = grid.cell * (0.5f + std::min(tan_theta, 3.0f));
    if (grid.Depth(p) <= (*zbuf)[static_cast<size_t>(iy) * grid.n + ix] + tol) bits[k >> 6] |= (1ull << (k & 63));
  }
}

struct Visibility {
  std::vector<Eigen::Vector3f> view_dirs_O;  // unit, from the part toward the sensor
  std::vector<uint64_t> bits;                // views x words
  size_t words = 0;
};

// Per-view self-visibility of the model's refine points from `views` directions on a Fibonacci sphere, z-buffers of
// the dense samples with cells of one refine step.
absl::StatusOr<Visibility> BuildVisibility(const PartModel& model, const std::vector<Eigen::Vector3f>& dense_O,
                                           int views, const StopCheck& stop) {
  const double D = model.diameter_m();
  const float cell = static_cast<float>(model.params().refine_step_rel * D);
  Visibility out;
  out.words = (model.refine_points_O().size() + 63) / 64;
  out.bits.assign(static_cast<size_t>(views) * out.words, 0);
  out.view_dirs_O.resize(views);
  const float golden = kPiF * (3.0f - std::sqrt(5.0f));
  const float half = static_cast<float>(0.5 * D) + 2.0f * cell;
  const int grid_n = static_cast<int>(std::ceil(2.0f * half / cell)) + 1;
  std::vector<float> zbuf(static_cast<size_t>(grid_n) * grid_n);
  for (int v = 0; v < views; ++v) {
    if (absl::Status s = CheckStop(stop); !s.ok()) return s;
    const float z = views == 1 ? 1.0f : 1.0f - 2.0f * (v + 0.5f) / views;
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const Eigen::Vector3f u(r * std::cos(golden * v), r * std::sin(golden * v), z);
    out.view_dirs_O[v] = u;
    const Eigen::Vector3f e1 = u.unitOrthogonal();
    const ViewGrid grid{model.centre_O(), u, e1, u.cross(e1), cell, half, grid_n};
    MarkVisible(model, dense_O, grid, &zbuf, out.bits.data() + static_cast<size_t>(v) * out.words);
  }
  return out;
}

// The turns X_OO' of `turns` that no element of the declared symmetry matches (rotations within 5 deg): a declared
// symmetry the mesh does not quite have (a shaft with a flat, declared round) is one all the same.
std::vector<Eigen::Isometry3d> WithoutDeclaredSymmetries(std::vector<Eigen::Isometry3d> turns,
                                                         const PartSymmetry& symmetry) {
  const std::vector<Eigen::Isometry3d> elements = symmetry.Elements(360);
  const auto declared = [&](const Eigen::Isometry3d& X_OO) {
    return std::any_of(elements.begin(), elements.end(), [&](const Eigen::Isometry3d& e) {
      return RotationAngleBetween(e, X_OO) < 5.0 * M_PI / 180.0;
    });
  };
  turns.erase(std::remove_if(turns.begin(), turns.end(), declared), turns.end());
  return turns;
}

// Whether the turn X_OO' maps the part's outer surface onto itself: at most 1 % of the refine points that some view
// sees, turned, lie farther than a refine step from every such point. A looser second test after the mesh's
// (part_symmetry.h: 0.1 % of its outer-surface samples within 0.5 % of the bounding diagonal), on what the model's
// views see.
bool SymmetricOnTheOutside(const PartModel& model, const Eigen::Isometry3d& X_OO) {
  const int views = static_cast<int>(model.params().visibility_views);
  std::vector<Eigen::Vector3f> outside_O;
  for (size_t k = 0; k < model.refine_points_O().size(); ++k) {
    for (int v = 0; v < views; ++v) {
      if (!model.RefinePointVisible(v, static_cast<int>(k))) continue;
      outside_O.push_back(model.refine_points_O()[k]);
      break;
    }
  }
  if (outside_O.empty()) return false;
  const float step_m = static_cast<float>(model.params().refine_step_rel * model.diameter_m());
  const PointGrid grid(&outside_O, step_m);
  const Eigen::Isometry3f X = X_OO.cast<float>();
  size_t off = 0;
  for (const Eigen::Vector3f& p_O : outside_O) off += grid.Nearest(X * p_O, step_m) < 0;
  return off <= outside_O.size() / 100;
}

}  // namespace


std::vector<Eigen::Isometry3d> PartSymmetry::Elements(int continuous_samples) const {
  std::vector<Eigen::Isometry3d> out;
  int n = 1;
  if (kind == Kind::kDiscrete) n = std::max(order, 1);
  if (kind == Kind::kContinuous) n = std::max(continuous_samples, 1);
  const Eigen::Vector3d axis = axis_O.normalized();
  for (int k = 0; k < n; ++k) {
    const double angle = 2.0 * M_PI * k / n;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translate(point_O);
    X.rotate(Eigen::AngleAxisd(angle, axis));
    X.translate(-point_O);
    out.push_back(X);
  }
  return out;
}

PoseDistance SymmetricPoseDistance(const Eigen::Isometry3d& X_SO1, const Eigen::Isometry3d& X_SO2,
                                   const PartSymmetry& symmetry) {
  PoseDistance d;
  d.translation_m = (X_SO1 * symmetry.point_O - X_SO2 * symmetry.point_O).norm();
  if (symmetry.kind == PartSymmetry::Kind::kContinuous) {
    const Eigen::Vector3d a1 = X_SO1.linear() * symmetry.axis_O.normalized();
    const Eigen::Vector3d a2 = X_SO2.linear() * symmetry.axis_O.normalized();
    d.rotation_rad = std::acos(std::clamp(a1.dot(a2), -1.0, 1.0));
    return d;
  }
  // Hot path (clustering, duplicate tests): no allocation. R_12 = R_1^T R_2; a discrete element adds a rotation
  // about the axis on the right: trace(R_12 * R_k), R_k = AngleAxis(2 pi k / N, axis).
  const Eigen::Matrix3d R12 = X_SO1.linear().transpose() * X_SO2.linear();
  const int n = symmetry.kind == PartSymmetry::Kind::kDiscrete ? std::max(1, symmetry.order) : 1;
  double best_cos = -1.0;
  for (int k = 0; k < n; ++k) {
    const double trace =
        k == 0 ? R12.trace()
               : (R12 * Eigen::AngleAxisd(2.0 * M_PI * k / n, symmetry.axis_O.normalized()).toRotationMatrix()).trace();
    best_cos = std::max(best_cos, std::clamp((trace - 1.0) * 0.5, -1.0, 1.0));
  }
  d.rotation_rad = std::acos(best_cos);
  return d;
}

Eigen::Isometry3f LocalFrameOf(const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  const Eigen::Matrix3f R_LP = Eigen::Quaternionf::FromTwoVectors(n, Eigen::Vector3f::UnitX()).toRotationMatrix();
  Eigen::Isometry3f X_LP = Eigen::Isometry3f::Identity();
  X_LP.linear() = R_LP;
  X_LP.translation() = -(R_LP * p);
  return X_LP;
}

bool PartModel::PairFeatureBins(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                                const Eigen::Vector3f& n2, float f[4]) const {
  const Eigen::Vector3f d = p2 - p1;
  const float dist = d.norm();
  if (dist < 1e-9f) return false;
  const Eigen::Vector3f u = d / dist;
  const float angle_step = kPiF / params_.angle_bins;
  f[0] = dist / static_cast<float>(distance_step_m_);
  f[1] = std::acos(std::clamp(n1.dot(u), -1.0f, 1.0f)) / angle_step;
  f[2] = std::acos(std::clamp(n2.dot(u), -1.0f, 1.0f)) / angle_step;
  f[3] = std::acos(std::clamp(n1.dot(n2), -1.0f, 1.0f)) / angle_step;
  return true;
}

int64_t PartModel::FeatureKey(int d_bin, int a1_bin, int a2_bin, int a3_bin) const {
  const int na = params_.angle_bins;
  if (d_bin < 0 || d_bin >= num_distance_bins_) return -1;
  if (a1_bin < 0 || a2_bin < 0 || a3_bin < 0 || a1_bin >= na || a2_bin >= na || a3_bin >= na) return -1;
  return ((static_cast<int64_t>(d_bin) * na + a1_bin) * na + a2_bin) * na + a3_bin;
}

int PartModel::NearestView(const Eigen::Vector3f& toward_sensor_O) const {
  int best = 0;
  float best_dot = -2.0f;
  for (size_t v = 0; v < view_dirs_O_.size(); ++v) {
    const float d = view_dirs_O_[v].dot(toward_sensor_O);
    if (d > best_dot) best_dot = d, best = static_cast<int>(v);
  }
  return best;
}

bool PartModel::IsSymmetryTurn(const Eigen::Isometry3d& X_OO) const {
  const Eigen::Vector3d c = centre_O_.cast<double>();
  return std::any_of(symmetry_elements_O_.begin(), symmetry_elements_O_.end(), [&](const Eigen::Isometry3d& e) {
    return RotationAngleBetween(e, X_OO) < 5.0 * M_PI / 180.0 &&
           (e * c - X_OO * c).norm() < 0.05 * diameter_m_;
  });
}

int64_t PartModel::memory_bytes() const {
  const auto vec3 = [](const std::vector<Eigen::Vector3f>& v) { return static_cast<int64_t>(v.capacity() * 12); };
  return static_cast<int64_t>(offsets_.capacity() * sizeof(uint32_t) + entries_.capacity() * sizeof(ModelPairEntry) +
                              X_LO_.capacity() * sizeof(Eigen::Isometry3f) + visibility_.capacity() * 8) +
         vec3(points_O_) + vec3(normals_O_) + vec3(refine_points_O_) + vec3(refine_normals_O_) + vec3(view_dirs_O_);
}

absl::StatusOr<std::shared_ptr<const PartModel>> PartModel::Build(const TriangleMesh& mesh_O,
                                                                  const PartModelParams& params,
                                                                  const StopCheck& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  if (absl::Status s = ValidateBuildInput(mesh_O, params); !s.ok()) return s;
  std::shared_ptr<PartModel> model(new PartModel());
  model->params_ = params;
  model->params_.symmetry.axis_O = params.symmetry.axis_O.normalized();

  // Dense samples: about 16 per (refine step)^2 of surface so that per-view z-buffers with refine-step cells have
  // no holes. The diameter is not known yet: the bounding-box diagonal bounds it from above.
  const double area = mesh_O.SurfaceArea();
  const double diag = mesh_O.BoundsDiagonal();
  const double dense_spacing = 0.25 * params.refine_step_rel * diag;
  const int dense_count = static_cast<int>(std::clamp(area / (dense_spacing * dense_spacing), 20000.0, 400000.0));
  const SurfaceSamples dense = SampleSurface(mesh_O, dense_count, params.seed, params.crease_angle_rad);

  Eigen::AlignedBox3f box;
  for (const auto& p : dense.points) box.extend(p);
  model->centre_O_ = box.center();
  // Pose distances and cluster means measure positions at symmetry.point_O. Any point on the axis describes the
  // same symmetry, so it is moved to the axis point nearest the part's centre (no symmetry: the centre itself):
  // measured at a point far from the part (a scan's model in sensor coordinates), a small rotation would move
  // it by more than the clustering radius.
  PartSymmetry& sym = model->params_.symmetry;
  const Eigen::Vector3d c = box.center().cast<double>();
  sym.point_O = sym.kind == PartSymmetry::Kind::kNone ? c : sym.point_O + (c - sym.point_O).dot(sym.axis_O) * sym.axis_O;
  model->diameter_m_ = SampleDiameter(dense.points);
  const double D = model->diameter_m_;
  model->sampling_step_m_ = params.sampling_step_rel * D;
  model->distance_step_m_ = model->sampling_step_m_;

  const float merge = static_cast<float>(params.normal_merge_angle_rad);
  absl::Status sampled = Subsample(dense, static_cast<float>(model->sampling_step_m_), merge, params.seed + 1,
                                   &model->points_O_, &model->normals_O_, stop);
  if (sampled.ok()) {
    sampled = Subsample(dense, static_cast<float>(params.refine_step_rel * D), merge, params.seed + 2,
                        &model->refine_points_O_, &model->refine_normals_O_, stop);
  }
  if (!sampled.ok()) return sampled;
  const int n = static_cast<int>(model->points_O_.size());
  if (n > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("part model: ", n, " voting points exceed 65535; raise sampling_step_rel"));
  }
  model->X_LO_.resize(n);
  for (int i = 0; i < n; ++i) model->X_LO_[i] = LocalFrameOf(model->points_O_[i], model->normals_O_[i]);

  model->num_distance_bins_ = static_cast<int>(std::floor(D / model->distance_step_m_)) + 1;
  absl::StatusOr<FeatureTable> table = BuildFeatureTable(*model, params.common_feature_share, stop);
  if (!table.ok()) return table.status();
  model->offsets_ = std::move(table->offsets);
  model->entries_ = std::move(table->entries);
  model->common_cell_min_entries_ = table->common_cell_min_entries;

  absl::StatusOr<Visibility> visibility = BuildVisibility(*model, dense.points, params.visibility_views, stop);
  if (!visibility.ok()) return visibility.status();
  model->view_dirs_O_ = std::move(visibility->view_dirs_O);
  model->visibility_ = std::move(visibility->bits);
  model->visibility_words_ = visibility->words;

  model->symmetry_elements_O_ = model->params_.symmetry.Elements(360);
  if (params.find_turn_overs) {
    if (absl::Status s = CheckStop(stop); !s.ok()) return s;
    absl::StatusOr<PartSymmetries> found = FindPartSymmetries(mesh_O);
    if (!found.ok()) return found.status();
    for (const Eigen::Isometry3d& e : found->elements) model->symmetry_elements_O_.push_back(e);
    absl::StatusOr<std::vector<Eigen::Isometry3d>> turns = FindTurnOvers(mesh_O, *found);
    if (!turns.ok()) return turns.status();
    for (const Eigen::Isometry3d& X_OO : WithoutDeclaredSymmetries(*std::move(turns), model->params_.symmetry)) {
      (SymmetricOnTheOutside(*model, X_OO) ? model->symmetry_elements_O_ : model->turn_overs_O_).push_back(X_OO);
    }
  }

  model->build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return std::shared_ptr<const PartModel>(std::move(model));
}

}  // namespace binpick
