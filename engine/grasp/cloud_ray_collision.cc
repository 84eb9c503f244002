#include "engine/grasp/cloud_ray_collision.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

// Slab test of the ray o + t d, t >= 0, against box; returns the [t0, t1] overlap (false when empty).
inline bool RayBox(const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::AlignedBox3f& box, float* t0,
                   float* t1) {
  float lo = 0.0f, hi = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0f) {
      if (o[k] < box.min()[k] || o[k] > box.max()[k]) return false;
      continue;
    }
    const float inv = 1.0f / d[k];
    float a = (box.min()[k] - o[k]) * inv, b = (box.max()[k] - o[k]) * inv;
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
    if (lo > hi) return false;
  }
  *t0 = lo;
  *t1 = hi;
  return true;
}

}  // namespace

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  }
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

namespace {

// The rays of a cloud before indexing, in input order: one per finite point, then one per filled pixel.
struct Rays {
  std::vector<Eigen::Vector3f> points_W, directions_W;
  std::vector<float> ranges;
  std::vector<uint8_t> filled;
  std::vector<int32_t> ray_of_pixel;  // organized clouds with hole filling: each pixel's ray, -1 = no return

  void Add(const Eigen::Vector3f& p_W, const Eigen::Vector3f& d_W, float range, uint8_t is_filled) {
    points_W.push_back(p_W);
    directions_W.push_back(d_W);
    ranges.push_back(range);
    filled.push_back(is_filled);
  }
};

// The ray from the sensor origin p_WS through every finite point; ray_of_pixel too when `index_pixels`.
// InvalidArgument for a point at the sensor origin.
absl::StatusOr<Rays> CollectRays(const PointCloud& cloud_W, const Eigen::Vector3f& p_WS, bool index_pixels) {
  Rays rays;
  rays.points_W.reserve(cloud_W.size());
  rays.directions_W.reserve(cloud_W.size());
  rays.ranges.reserve(cloud_W.size());
  rays.filled.reserve(cloud_W.size());
  rays.ray_of_pixel.assign(index_pixels ? cloud_W.size() : 0, -1);
  for (size_t k = 0; k < cloud_W.points.size(); ++k) {
    const Eigen::Vector3f& p = cloud_W.points[k];
    if (!p.allFinite()) continue;
    const Eigen::Vector3f d = p - p_WS;
    const float r = d.norm();
    if (!(r > 1e-6f)) return absl::InvalidArgumentError("RayCloud: a cloud point lies at the sensor origin");
    if (index_pixels) rays.ray_of_pixel[k] = static_cast<int32_t>(rays.points_W.size());
    rays.Add(p, d / r, r, 0);
  }
  return rays;
}

// Conservative hole filling of a w x h organized cloud: a missing pixel with valid pixels on more than one side
// within `rad` gets a ray along the mean of their directions from the nearest of their ranges. A summed-area
// table of the valid pixels skips, in O(1), the missing pixels with fewer than 3 valid neighbours (most of them:
// the sky around the bin, wide dropouts). Returns the number of rays added.
int FillHoles(int w, int h, int rad, const Eigen::Vector3f& p_WS, Rays* rays) {
  const std::vector<int32_t>& ray_of_pixel = rays->ray_of_pixel;
  std::vector<int32_t> valid_sum(static_cast<size_t>(w + 1) * (h + 1), 0);
  for (int v = 0; v < h; ++v) {
    int32_t row = 0;
    for (int u = 0; u < w; ++u) {
      row += ray_of_pixel[static_cast<size_t>(v) * w + u] >= 0 ? 1 : 0;
      valid_sum[static_cast<size_t>(v + 1) * (w + 1) + u + 1] = valid_sum[static_cast<size_t>(v) * (w + 1) + u + 1] + row;
    }
  }
  const size_t num_valid = rays->points_W.size();
  int num_filled = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (ray_of_pixel[static_cast<size_t>(v) * w + u] >= 0) continue;
      const int u0 = std::max(0, u - rad), u1 = std::min(w - 1, u + rad);
      const int v0 = std::max(0, v - rad), v1 = std::min(h - 1, v + rad);
      const int32_t around = valid_sum[static_cast<size_t>(v1 + 1) * (w + 1) + u1 + 1] -
                             valid_sum[static_cast<size_t>(v0) * (w + 1) + u1 + 1] -
                             valid_sum[static_cast<size_t>(v1 + 1) * (w + 1) + u0] +
                             valid_sum[static_cast<size_t>(v0) * (w + 1) + u0];
      if (around < 3) continue;
      Eigen::Vector3f sum_dir = Eigen::Vector3f::Zero();
      float min_range = std::numeric_limits<float>::infinity();
      int count = 0;
      for (int vv = v0; vv <= v1; ++vv) {
        for (int uu = u0; uu <= u1; ++uu) {
          const int32_t i = ray_of_pixel[static_cast<size_t>(vv) * w + uu];
          if (i < 0 || static_cast<size_t>(i) >= num_valid) continue;
          sum_dir += rays->directions_W[i];
          min_range = std::min(min_range, rays->ranges[i]);
          ++count;
        }
      }
      // Needs valid pixels on more than one side, so the edge of the sensor's view is not extended outwards.
      if (count < 3 || sum_dir.norm() <= 0.0f) continue;
      const Eigen::Vector3f d = sum_dir.normalized();
      rays->Add(p_WS + d * min_range, d, min_range, 1);
      ++num_filled;
    }
  }
  return num_filled;
}

// The angular index's layout: a virtual pinhole around the mean viewing direction, cells of (u, v) tangent
// coordinates, and each ray's cell (-1 for the wide rays, more than ~78 deg off the axis).
struct AngularGrid {
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitZ(), e1_W = Eigen::Vector3d::UnitX(), e2_W = Eigen::Vector3d::UnitY();
  double u_min = 0.0, v_min = 0.0, cell = 1.0;
  int cols = 1, rows = 1;
  std::vector<int32_t> cell_of;
};

AngularGrid LayOutAngularGrid(const std::vector<Eigen::Vector3f>& directions_W, double cell_size) {
  AngularGrid grid;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& d : directions_W) mean += d.cast<double>();
  grid.axis_W = mean.norm() > 1e-9 ? mean.normalized() : Eigen::Vector3d::UnitZ();
  grid.e1_W = grid.axis_W.unitOrthogonal();
  grid.e2_W = grid.axis_W.cross(grid.e1_W);
  grid.cell = cell_size;
  const size_t n = directions_W.size();
  std::vector<double> us(n), vs(n);
  std::vector<bool> wide(n, false);
  double u_min = INFINITY, u_max = -INFINITY, v_min = INFINITY, v_max = -INFINITY;
  constexpr double kMinAxial = 0.2;  // directions more than ~78 deg off the axis go to the wide list
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = directions_W[i].cast<double>();
    const double w = d.dot(grid.axis_W);
    if (w < kMinAxial) {
      wide[i] = true;
      continue;
    }
    us[i] = d.dot(grid.e1_W) / w;
    vs[i] = d.dot(grid.e2_W) / w;
    u_min = std::min(u_min, us[i]);
    u_max = std::max(u_max, us[i]);
    v_min = std::min(v_min, vs[i]);
    v_max = std::max(v_max, vs[i]);
  }
  if (!(u_min <= u_max)) u_min = u_max = v_min = v_max = 0.0;
  grid.u_min = u_min;
  grid.v_min = v_min;
  grid.cols = std::max(1, static_cast<int>(std::floor((u_max - u_min) / grid.cell)) + 1);
  grid.rows = std::max(1, static_cast<int>(std::floor((v_max - v_min) / grid.cell)) + 1);
  if (static_cast<int64_t>(grid.cols) * grid.rows > 4'000'000) {  // keep the grid bounded
    const double scale = std::sqrt(static_cast<double>(grid.cols) * grid.rows / 4'000'000.0);
    grid.cell *= scale;
    grid.cols = std::max(1, static_cast<int>(std::floor((u_max - u_min) / grid.cell)) + 1);
    grid.rows = std::max(1, static_cast<int>(std::floor((v_max - v_min) / grid.cell)) + 1);
  }
  grid.cell_of.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    if (wide[i]) continue;
    const int col = std::min(grid.cols - 1, static_cast<int>((us[i] - u_min) / grid.cell));
    const int row = std::min(grid.rows - 1, static_cast<int>((vs[i] - v_min) / grid.cell));
    grid.cell_of[i] = row * grid.cols + col;
  }
  return grid;
}

}  // namespace

absl::StatusOr<RayCloud> RayCloud::Build(const PointCloud& cloud_W, const Eigen::Vector3d& p_WS,
                                         const RayCloudParams& params) {
  if (!p_WS.allFinite()) return absl::InvalidArgumentError("RayCloud: the sensor origin p_WS is not finite");
  if (!(params.cell_size > 0.0) || !std::isfinite(params.cell_size)) {
    return absl::InvalidArgumentError("RayCloud: cell_size must be finite and > 0");
  }
  if (params.hole_fill_radius_px < 0) return absl::InvalidArgumentError("RayCloud: hole_fill_radius_px < 0");
  RayCloud out;
  out.p_WS_ = p_WS;
  const Eigen::Vector3f p_WS_f = p_WS.cast<float>();
  const bool fill_holes = cloud_W.organized() && params.hole_fill_radius_px > 0;
  absl::StatusOr<Rays> rays = CollectRays(cloud_W, p_WS_f, fill_holes);
  if (!rays.ok()) return rays.status();
  if (fill_holes) {
    out.num_filled_ = FillHoles(cloud_W.width, cloud_W.height, params.hole_fill_radius_px, p_WS_f, &*rays);
  }
  const AngularGrid grid = LayOutAngularGrid(rays->directions_W, params.cell_size);
  out.axis_W_ = grid.axis_W;
  out.e1_W_ = grid.e1_W;
  out.e2_W_ = grid.e2_W;
  out.cell_ = grid.cell;
  out.u_min_ = grid.u_min;
  out.v_min_ = grid.v_min;
  out.cols_ = grid.cols;
  out.rows_ = grid.rows;
  // Counting sort of the rays by cell (better locality), the wide rays last.
  const size_t n = rays->points_W.size();
  std::vector<int32_t> count(static_cast<size_t>(out.cols_) * out.rows_ + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    if (grid.cell_of[i] >= 0) ++count[grid.cell_of[i] + 1];
  }
  for (size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
  out.cell_start_ = count;
  const int32_t num_gridded = count.back();
  std::vector<int32_t> order(n);
  std::vector<int32_t> fill = count;
  int32_t next_wide = num_gridded;
  for (size_t i = 0; i < n; ++i) {
    order[grid.cell_of[i] < 0 ? next_wide++ : fill[grid.cell_of[i]]++] = static_cast<int32_t>(i);
  }
  out.points_W_.resize(n);
  out.directions_W_.resize(n);
  out.ranges_.resize(n);
  out.filled_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    out.filled_[k] = rays->filled[order[k]];
    out.points_W_[k] = rays->points_W[order[k]];
    out.directions_W_[k] = rays->directions_W[order[k]];
    out.ranges_[k] = rays->ranges[order[k]];
  }
  for (int32_t k = num_gridded; k < static_cast<int32_t>(n); ++k) out.wide_points_.push_back(k);
  out.cell_min_range_.assign(static_cast<size_t>(out.cols_) * out.rows_, std::numeric_limits<float>::infinity());
  for (size_t c = 0; c < out.cell_min_range_.size(); ++c) {
    for (int32_t k = out.cell_start_[c]; k < out.cell_start_[c + 1]; ++k) {
      out.cell_min_range_[c] = std::min(out.cell_min_range_[c], out.ranges_[k]);
    }
  }
  out.labels_.assign(n, 0);
  out.held_labels_.assign(n, 0);
  return out;
}

void RayCloud::PointsWhoseRaysMayReach(const Eigen::AlignedBox3d& box_K, const Eigen::Isometry3d& X_WK,
                                       std::vector<int32_t>* indices) const {
  indices->clear();
  ForEachInWindow(WindowOf(box_K, X_WK), [indices](int32_t i) {
    indices->push_back(i);
    return true;
  });
}

RayCloud::CellWindow RayCloud::WindowOf(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& X_WK) const {
  CellWindow win;
  if (box.isEmpty() || points_W_.empty()) return win;
  double u_lo = INFINITY, u_hi = -INFINITY, v_lo = INFINITY, v_hi = -INFINITY, r_max = 0.0;
  bool behind = false;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d q = X_WK * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)) - p_WS_;
    const double r = q.norm();
    r_max = std::max(r_max, r);
    const double w = q.dot(axis_W_);
    if (w <= 1e-6 * r || w <= 0.0) {
      behind = true;
      continue;
    }
    u_lo = std::min(u_lo, q.dot(e1_W_) / w);
    u_hi = std::max(u_hi, q.dot(e1_W_) / w);
    v_lo = std::min(v_lo, q.dot(e2_W_) / w);
    v_hi = std::max(v_hi, q.dot(e2_W_) / w);
  }
  win.empty = false;
  win.r_limit = static_cast<float>(r_max) * (1.0f + 1e-6f) + 1e-6f;
  if (behind) {  // the box reaches the sensor's side plane: the projection is unbounded; keep it exact
    win.all = true;
    return win;
  }
  win.c0 = std::max(0, static_cast<int>(std::floor((u_lo - u_min_) / cell_)));
  win.c1 = std::min(cols_ - 1, static_cast<int>(std::floor((u_hi - u_min_) / cell_)));
  win.r0 = std::max(0, static_cast<int>(std::floor((v_lo - v_min_) / cell_)));
  win.r1 = std::min(rows_ - 1, static_cast<int>(std::floor((v_hi - v_min_) / cell_)));
  return win;
}

void RayCloud::AppendPointsWhoseRaysMayReach(const Eigen::AlignedBox3f& box_K, const Eigen::Isometry3d& X_WK,
                                             std::vector<int32_t>* indices) const {
  ForEachPointWhoseRayMayReach(box_K, X_WK, [indices](int32_t i) {
    indices->push_back(i);
    return true;
  });
}

absl::Status RayCloud::LabelInstances(const TriangleMesh& mesh_O, const std::vector<Eigen::Isometry3d>& X_WO,
                                      const InstanceLabelParams& params) {
  if (mesh_O.triangles.empty()) return absl::InvalidArgumentError("RayCloud::LabelInstances: empty part mesh");
  if (!(params.tolerance_m > 0.0) || !std::isfinite(params.tolerance_m)) {
    return absl::InvalidArgumentError("RayCloud::LabelInstances: tolerance_m must be finite and > 0");
  }
  if (!(params.held_tolerance_m >= params.tolerance_m) || !std::isfinite(params.held_tolerance_m)) {
    return absl::InvalidArgumentError("RayCloud::LabelInstances: held_tolerance_m must be finite and >= tolerance_m");
  }
  std::fill(labels_.begin(), labels_.end(), 0);
  std::fill(held_labels_.begin(), held_labels_.end(), 0);
  const double tol = params.tolerance_m, held_tol = params.held_tolerance_m;
  Eigen::AlignedBox3d bounds_O = mesh_O.Bounds();
  bounds_O.min().array() -= held_tol;
  bounds_O.max().array() += held_tol;
  double voxel = tol / 3.0;
  Eigen::Vector3i dims;
  for (;;) {
    dims = ((bounds_O.sizes() / voxel).array().ceil().cast<int>() + 1).matrix();
    if (static_cast<int64_t>(dims.x()) * dims.y() * dims.z() <= params.max_voxels) break;
    voxel *= 1.26;
  }
  // Per voxel: 2 = its centre lies within tol of the surface (explained), 1 = within held_tol (held), 0 = neither.
  std::vector<uint8_t> band(static_cast<size_t>(dims.x()) * dims.y() * dims.z(), 0);
  auto voxel_index = [&](int x, int y, int z) { return (static_cast<size_t>(z) * dims.y() + y) * dims.x() + x; };
  for (const auto& t : mesh_O.triangles) {
    const Eigen::Vector3d &a = mesh_O.vertices[t[0]], &b = mesh_O.vertices[t[1]], &c = mesh_O.vertices[t[2]];
    const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c).array() - held_tol;
    const Eigen::Vector3d hi = a.cwiseMax(b).cwiseMax(c).array() + held_tol;
    const Eigen::Vector3i i0 = ((lo - bounds_O.min()) / voxel).array().floor().cast<int>().max(0);
    const Eigen::Vector3i i1 = ((hi - bounds_O.min()) / voxel).array().ceil().cast<int>().min(dims.array() - 1);
    // A voxel centre farther than held_tol from the triangle's plane is farther than that from the triangle:
    // skipped without the exact distance (most of a large face's bounding box).
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    const double normal_norm = normal.norm();
    const Eigen::Vector3d unit = normal_norm > 0.0 ? Eigen::Vector3d(normal / normal_norm) : Eigen::Vector3d::Zero();
    const double plane_tol = held_tol * (1.0 + 1e-9);
    for (int z = i0.z(); z <= i1.z(); ++z) {
      for (int y = i0.y(); y <= i1.y(); ++y) {
        for (int x = i0.x(); x <= i1.x(); ++x) {
          uint8_t& cell = band[voxel_index(x, y, z)];
          if (cell == 2) continue;
          const Eigen::Vector3d centre = bounds_O.min() + (Eigen::Vector3d(x, y, z).array() + 0.5).matrix() * voxel;
          if (std::abs(unit.dot(centre - a)) > plane_tol) continue;
          const double d = PointTriangleDistance(centre, a, b, c);
          if (d <= tol) cell = 2;
          else if (d <= held_tol) cell = 1;
        }
      }
    }
  }
  const double march_m = bounds_O.sizes().maxCoeff();
  std::vector<int32_t> candidates;
  const int count = std::min<int>(static_cast<int>(X_WO.size()), kMaxLabelledInstances);
  for (int inst = 0; inst < count; ++inst) {
    PointsWhoseRaysMayReach(bounds_O, X_WO[inst], &candidates);
    const Eigen::Isometry3f X_OW = X_WO[inst].inverse().cast<float>();
    const Eigen::Vector3f min_O = bounds_O.min().cast<float>();
    for (int32_t i : candidates) {
      auto band_at = [&](const Eigen::Vector3f& p_W) -> int {
        const Eigen::Vector3f g = (X_OW * p_W - min_O) / static_cast<float>(voxel);
        if (!(g.minCoeff() >= 0.0f)) return 0;
        const int x = static_cast<int>(g.x()), y = static_cast<int>(g.y()), z = static_cast<int>(g.z());
        if (x >= dims.x() || y >= dims.y() || z >= dims.z()) return 0;
        return band[voxel_index(x, y, z)];
      };
      int level = band_at(points_W_[i]);
      // A filled (missing) pixel is unknown along its whole viewing ray: it is explained by the instance when
      // that ray passes through the instance's surface band within the part's size (e.g. a grazing side wall).
      for (float t = 0.0f; filled_[i] && level < 2 && t <= static_cast<float>(march_m); t += static_cast<float>(voxel)) {
        level = std::max(level, band_at(points_W_[i] + t * directions_W_[i]));
      }
      if (level == 2) labels_[i] |= (uint64_t{1} << inst);
      if (level >= 1) held_labels_[i] |= (uint64_t{1} << inst);
    }
  }
  return absl::OkStatus();
}

int64_t RayCloud::num_explained_by(int instance) const {
  int64_t n = 0;
  for (size_t i = 0; i < labels_.size(); ++i) n += ExplainedBy(static_cast<int32_t>(i), instance) ? 1 : 0;
  return n;
}

namespace {

// Overlap of the ray o + t d, t >= 0, with any of the boxes: the hull [t0, t1] of the overlaps. Boxes before
// `first` are tested too when `skip_if_earlier`: a ray that overlaps one of them was handled with that box.
enum class BoxesOverlap { kNone, kEarlier, kYes };
inline BoxesOverlap RayComponentBoxes(const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                                      const std::vector<Eigen::AlignedBox3f>& boxes, size_t first, float* t0,
                                      float* t1) {
  float b0, b1;
  if (!RayBox(o, d, boxes[first], &b0, &b1)) return BoxesOverlap::kNone;
  for (size_t c = 0; c < first; ++c) {
    float e0, e1;
    if (RayBox(o, d, boxes[c], &e0, &e1)) return BoxesOverlap::kEarlier;
  }
  *t0 = b0;
  *t1 = b1;
  for (size_t c = first + 1; c < boxes.size(); ++c) {
    float e0, e1;
    if (RayBox(o, d, boxes[c], &e0, &e1)) {
      *t0 = std::min(*t0, e0);
      *t1 = std::max(*t1, e1);
    }
  }
  return BoxesOverlap::kYes;
}

// RayCulling::kComponentBounds (see the header). Each ray is handled once per level, with the first component
// box it overlaps; it is cast over the hull of its overlaps with all the level's boxes, which holds every
// crossing of the level's closed components.
CloudRayTestResult TestBodyByComponents(const GripperCollisionModel& body, const RayCloud& cloud,
                                        const Eigen::Isometry3d& X_WK, const CloudRayTestOptions& options) {
  CloudRayTestResult result;
  result.points_total = static_cast<int64_t>(cloud.size());
  const Eigen::Isometry3f X_KW = X_WK.inverse().cast<float>();
  const Eigen::Matrix3f R_KW = X_KW.linear();
  // Level 0: the collision mesh; level k + 1: clearance shell k. Returns the rays that hit the level's mesh
  // (stops at the first when `stop`); counts excluded and cast rays on level 0 only.
  auto test_level = [&](int level, bool stop) -> int {
    const std::vector<Eigen::AlignedBox3f>& boxes = body.component_bounds_B(level);
    const EmbreeScene& scene = level == 0 ? body.collision_scene_B() : body.clearance_shell_B(level - 1);
    int hits = 0;
    for (size_t c = 0; c < boxes.size(); ++c) {
      const bool go_on = cloud.ForEachPointWhoseRayMayReach(boxes[c], X_WK, [&](int32_t i) {
        Ray ray;
        ray.origin_F = X_KW * cloud.point_W(i);
        ray.direction_F = R_KW * cloud.direction_W(i);
        float t0, t1;
        if (RayComponentBoxes(ray.origin_F, ray.direction_F, boxes, c, &t0, &t1) != BoxesOverlap::kYes) return true;
        if ((options.exclude_all_picked ? cloud.HeldBy(i, options.picked_instance)
                                        : cloud.ExplainedBy(i, options.picked_instance) &&
                                              body.InContactZone(ray.origin_F)) ||
            (options.ignore_beyond_plane &&
             options.plane_normal_W.dot(cloud.point_W(i)) > options.plane_offset_W)) {
          if (level == 0) ++result.points_excluded;
          return true;
        }
        ray.t_near = t0;
        ray.t_far = t1 * (1.0f + 1e-6f) + 1e-6f;
        ++result.rays_cast;
        if (scene.Occluded(ray)) {
          ++hits;
          if (stop) return false;
        }
        return true;
      });
      if (!go_on) break;
    }
    return hits;
  };
  result.hits = test_level(0, options.stop_at_first_hit);
  result.points_culled = result.points_total - result.points_excluded - result.rays_cast;
  if (result.hits > 0) {
    result.clearance_m = 0.0;
    return result;
  }
  result.clearance_m = std::numeric_limits<double>::infinity();
  if (!options.measure_clearance) return result;
  // Innermost shell first: the first one a ray touches bounds the clearance (the shells are nested).
  for (int k = 0; k < body.num_clearance_shells(); ++k) {
    if (test_level(k + 1, true) > 0) {
      result.clearance_m = k == 0 ? 0.0 : body.clearance_level_m(k - 1);
      break;
    }
  }
  return result;
}

}  // namespace

CloudRayTestResult TestBodyAgainstCloud(const GripperCollisionModel& body, const RayCloud& cloud,
                                        const Eigen::Isometry3d& X_WK, const CloudRayTestOptions& options) {
  if (options.culling == RayCulling::kComponentBounds) return TestBodyByComponents(body, cloud, X_WK, options);
  CloudRayTestResult result;
  result.points_total = static_cast<int64_t>(cloud.size());
  const bool shells = options.measure_clearance && body.num_clearance_shells() > 0;
  const Eigen::AlignedBox3d& bounds_K = shells ? body.outer_bounds_B() : body.collision_bounds_B();
  const Eigen::AlignedBox3f box_K = bounds_K.cast<float>();
  const Eigen::Isometry3f X_KW = X_WK.inverse().cast<float>();
  const Eigen::Matrix3f R_KW = X_KW.linear();

  std::vector<int32_t> indices;
  if (options.culling == RayCulling::kAngularIndexBounds) {
    cloud.PointsWhoseRaysMayReach(bounds_K, X_WK, &indices);
  } else {
    indices.resize(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) indices[i] = static_cast<int32_t>(i);
  }
  result.points_culled = result.points_total - static_cast<int64_t>(indices.size());
  // Innermost clearance level touched by any ray: num_shells = none touched (clear beyond the outermost).
  int innermost_touched = shells ? body.num_clearance_shells() : 0;
  const int num_shells = body.num_clearance_shells();
  for (int32_t i : indices) {
    Ray ray;
    ray.origin_F = X_KW * cloud.point_W(i);
    ray.direction_F = R_KW * cloud.direction_W(i);
    if ((options.exclude_all_picked ? cloud.HeldBy(i, options.picked_instance)
                                    : cloud.ExplainedBy(i, options.picked_instance) &&
                                          body.InContactZone(ray.origin_F)) ||
        (options.ignore_beyond_plane && options.plane_normal_W.dot(cloud.point_W(i)) > options.plane_offset_W)) {
      ++result.points_excluded;
      continue;
    }
    if (options.culling != RayCulling::kNone) {
      float t0, t1;
      if (!RayBox(ray.origin_F, ray.direction_F, box_K, &t0, &t1)) {
        ++result.points_culled;
        continue;
      }
      ray.t_near = t0;
      ray.t_far = t1 * (1.0f + 1e-6f) + 1e-6f;
    }
    if (shells) {
      // Outermost shell first: most rays that come near the body stop there.
      int level = num_shells;  // index of the innermost shell this ray touches
      for (int k = num_shells - 1; k >= 0; --k) {
        ++result.rays_cast;
        if (!body.clearance_shell_B(k).Occluded(ray)) break;
        level = k;
      }
      innermost_touched = std::min(innermost_touched, level);
      if (level != 0) continue;  // the innermost shell is clear: so is the collision mesh inside it
    }
    ++result.rays_cast;
    if (body.collision_scene_B().Occluded(ray)) {
      ++result.hits;
      if (options.stop_at_first_hit) break;
    }
  }
  if (result.hits > 0) {
    result.clearance_m = 0.0;
  } else if (!shells || innermost_touched == num_shells) {
    result.clearance_m = std::numeric_limits<double>::infinity();
  } else {
    // Touches shell k (inflated by level k) but not shell k-1 (or the collision mesh when k = 0).
    result.clearance_m = innermost_touched == 0 ? 0.0 : body.clearance_level_m(innermost_touched - 1);
  }
  return result;
}

}  // namespace binpick
