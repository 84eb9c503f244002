#include "engine/cloud/scene_preparation.h"

#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <thread>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/geometry/key_sort.h"
#include "engine/common/stopwatch.h"
// The recognition's hash grid (radius queries without allocation); it depends on nothing above engine/geometry.
#include "engine/recognition3d/point_grid.h"

namespace binpick {
namespace {

using Clock = StageClock;

bool FiniteNormal(const Eigen::Vector3f& n) { return n.allFinite() && n.squaredNorm() > 1e-12f; }

// Turns n toward the sensor origin (n . (0 - p) >= 0); returns true when it flipped it.
bool OrientTowardSensor(const Eigen::Vector3f& p_S, Eigen::Vector3f* n_S) {
  if (n_S->dot(p_S) > 0.0f) {
    *n_S = -*n_S;
    return true;
  }
  return false;
}

// Voxel subsampling: one point per occupied voxel, the centroid of its points (and the renormalised mean of their
// normals, when present). Hand-written rather than pcl::VoxelGrid: 64-bit voxel keys never overflow (VoxelGrid
// silently returns its input when leaf size vs. extent overflows 32-bit indices), and sorting (key, index) pairs
// keeps the output deterministic and ordered by voxel.
// (voxel key, point index) pairs sorted by key: the points of one voxel are consecutive.
std::vector<std::pair<uint64_t, uint32_t>> SortedVoxelKeys(const std::vector<Eigen::Vector3f>& points, double voxel_m) {
  const size_t n = points.size();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double inv = 1.0 / voxel_m;
  // Voxel indices packed densely over the cloud's extent (lexicographic in x, y, z), capped at 2 million voxels
  // per axis (2 km at 1 mm): a compact key needs few radix passes.
  const auto cells = [&](int axis) {
    return static_cast<uint64_t>(std::min(std::floor((hi[axis] - lo[axis]) * inv), 2097151.0)) + 1;
  };
  const uint64_t ny = cells(1), nz = cells(2);
  std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q = ((points[i] - lo).cast<double>() * inv).array().floor();
    const uint64_t ix = static_cast<uint64_t>(std::min(q.x(), 2097151.0));
    const uint64_t iy = std::min(static_cast<uint64_t>(std::min(q.y(), 2097151.0)), ny - 1);
    const uint64_t iz = std::min(static_cast<uint64_t>(std::min(q.z(), 2097151.0)), nz - 1);
    keyed[i] = {(ix * ny + iy) * nz + iz, static_cast<uint32_t>(i)};
  }
  SortByKey(&keyed);
  return keyed;
}

PointCloud VoxelSubsample(const PointCloud& cloud, double voxel_m) {
  const size_t n = cloud.points.size();
  const bool with_normals = cloud.has_normals();
  const std::vector<std::pair<uint64_t, uint32_t>> keyed = SortedVoxelKeys(cloud.points, voxel_m);
  PointCloud out;
  for (size_t begin = 0; begin < n;) {
    size_t end = begin;
    Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();
    Eigen::Vector3d sum_n = Eigen::Vector3d::Zero();
    while (end < n && keyed[end].first == keyed[begin].first) {
      const uint32_t i = keyed[end].second;
      sum_p += cloud.points[i].cast<double>();
      if (with_normals && FiniteNormal(cloud.normals[i])) sum_n += cloud.normals[i].cast<double>();
      ++end;
    }
    out.points.push_back((sum_p / static_cast<double>(end - begin)).cast<float>());
    if (with_normals) {
      const double length = sum_n.norm();
      const float nan = std::numeric_limits<float>::quiet_NaN();
      out.normals.push_back(length > 1e-9 ? Eigen::Vector3f((sum_n / length).cast<float>()) : Eigen::Vector3f(nan, nan, nan));
    }
    begin = end;
  }
  return out;
}

// Indices of the finite points of cloud_S inside params.roi_W and params.roi_S (each when set), in order; counts
// the finite points into *finite_points.
std::vector<int32_t> CropToRoi(const PointCloud& cloud_S, const ScenePreparationParams& params,
                               int64_t* finite_points) {
  std::vector<int32_t> kept;
  kept.reserve(cloud_S.size());
  const Eigen::Isometry3f X_WS = params.X_WS.cast<float>();
  const std::optional<Eigen::AlignedBox3f> roi_W =
      params.roi_W.has_value() ? std::optional<Eigen::AlignedBox3f>(params.roi_W->cast<float>()) : std::nullopt;
  const std::optional<Eigen::AlignedBox3f> roi_S =
      params.roi_S.has_value() ? std::optional<Eigen::AlignedBox3f>(params.roi_S->cast<float>()) : std::nullopt;
  for (size_t i = 0; i < cloud_S.points.size(); ++i) {
    const Eigen::Vector3f& p_S = cloud_S.points[i];
    if (!p_S.allFinite()) continue;
    ++*finite_points;
    if (roi_W.has_value() && !roi_W->contains(X_WS * p_S)) continue;
    if (roi_S.has_value() && !roi_S->contains(p_S)) continue;
    kept.push_back(static_cast<int32_t>(i));
  }
  return kept;
}

// The points per occupied voxel of sorted voxel keys, in key order.
std::vector<uint32_t> VoxelCounts(const std::vector<std::pair<uint64_t, uint32_t>>& keyed) {
  std::vector<uint32_t> counts;
  for (size_t begin = 0; begin < keyed.size();) {
    size_t end = begin;
    while (end < keyed.size() && keyed[end].first == keyed[begin].first) ++end;
    counts.push_back(static_cast<uint32_t>(end - begin));
    begin = end;
  }
  return counts;
}

// The median of `counts` (0 when empty).
uint32_t MedianCount(std::vector<uint32_t> counts) {
  if (counts.empty()) return 0;
  std::nth_element(counts.begin(), counts.begin() + counts.size() / 2, counts.end());
  return counts[counts.size() / 2];
}

// Voxel subsampling of a dense unorganized cloud with one PCA normal per voxel from its own points (NaN below
// min_points). Returns false (and leaves *out alone) when the cloud is too sparse for that: fewer than min_points
// points in the median voxel.
bool VoxelSubsampleWithPcaNormals(const PointCloud& cloud, double voxel_m, int min_points, PointCloud* out) {
  const std::vector<std::pair<uint64_t, uint32_t>> keyed = SortedVoxelKeys(cloud.points, voxel_m);
  const std::vector<uint32_t> counts = VoxelCounts(keyed);
  if (counts.empty() || MedianCount(counts) < static_cast<uint32_t>(min_points)) return false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out->points.clear();
  out->normals.clear();
  size_t begin = 0;
  for (const uint32_t count : counts) {
    const Eigen::Vector3f origin = cloud.points[keyed[begin].second];
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
    for (size_t k = begin; k < begin + count; ++k) {
      const Eigen::Vector3d d = (cloud.points[keyed[k].second] - origin).cast<double>();
      sum += d;
      sum_sq.noalias() += d * d.transpose();
    }
    begin += count;
    const Eigen::Vector3d mean = sum / count;
    out->points.push_back(origin + mean.cast<float>());
    if (count < static_cast<uint32_t>(min_points)) {
      out->normals.emplace_back(nan, nan, nan);
      continue;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(sum_sq / count - mean * mean.transpose());
    const Eigen::Vector3d n = eig.eigenvectors().col(0);
    out->normals.push_back(n.allFinite() && n.squaredNorm() > 1e-12 ? Eigen::Vector3f(n.normalized().cast<float>())
                                                                    : Eigen::Vector3f(nan, nan, nan));
  }
  return true;
}

// Focal length in pixels of an organized cloud from a pinhole sensor: the median step of x/z (and y/z) between
// neighbouring valid pixels is 1/f.
double OrganizedFocalPx(const PointCloud& cloud_S) {
  std::vector<float> steps;
  const int w = cloud_S.width, h = cloud_S.height;
  const int stride = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(w) * h / 4000.0)));
  for (int v = 0; v + 1 < h; v += stride) {
    for (int u = 0; u + 1 < w; u += stride) {
      const Eigen::Vector3f& p = cloud_S.points[static_cast<size_t>(v) * w + u];
      const Eigen::Vector3f& px = cloud_S.points[static_cast<size_t>(v) * w + u + 1];
      const Eigen::Vector3f& py = cloud_S.points[static_cast<size_t>(v + 1) * w + u];
      if (!p.allFinite() || p.z() <= 0.0f) continue;
      if (px.allFinite() && px.z() > 0.0f) steps.push_back(std::abs(px.x() / px.z() - p.x() / p.z()));
      if (py.allFinite() && py.z() > 0.0f) steps.push_back(std::abs(py.y() / py.z() - p.y() / p.z()));
    }
  }
  if (steps.empty()) return 0.0;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const float step = steps[steps.size() / 2];
  return step > 1e-9f ? 1.0 / step : 0.0;
}

// The neighbourhood sums of a PCA normal: offsets d of the neighbours from the centre, summed and as outer products.
struct NeighbourSums {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
  int count = 0;

  void Add(const Eigen::Vector3f& d) {
    const Eigen::Vector3d dd = d.cast<double>();
    sum += dd;
    sum_sq.noalias() += dd * dd.transpose();
    ++count;
  }
  // The direction of least spread (NaN when fewer than min_neighbours or degenerate). Not oriented.
  Eigen::Vector3f Normal(int min_neighbours) const {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    if (count < min_neighbours) return Eigen::Vector3f(nan, nan, nan);
    const Eigen::Vector3d mean = sum / count;
    const Eigen::Matrix3d cov = sum_sq / count - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);
    const Eigen::Vector3d n = eig.eigenvectors().col(0);  // smallest eigenvalue first
    if (!n.allFinite() || n.squaredNorm() < 1e-12) return Eigen::Vector3f(nan, nan, nan);
    return n.normalized().cast<float>();
  }
};

// PCA normal at pixel `centre` of an organized cloud from the valid pixels of the window that lie within radius_m
// of it in 3D (NaN when fewer than min_neighbours). Not oriented.
Eigen::Vector3f PixelWindowNormal(const PointCloud& cloud_S, int32_t centre, double radius_m, double focal_px,
                                  int min_neighbours) {
  const Eigen::Vector3f& c = cloud_S.points[centre];
  const int w = cloud_S.width, h = cloud_S.height;
  const int u0 = centre % w, v0 = centre / w;
  const int half = std::clamp(static_cast<int>(std::ceil(radius_m * focal_px / std::max(1e-6f, c.z()))), 1, 15);
  const float r2 = static_cast<float>(radius_m * radius_m);
  NeighbourSums sums;
  for (int v = std::max(0, v0 - half); v <= std::min(h - 1, v0 + half); ++v) {
    const Eigen::Vector3f* row = cloud_S.points.data() + static_cast<size_t>(v) * w;
    for (int u = std::max(0, u0 - half); u <= std::min(w - 1, u0 + half); ++u) {
      const Eigen::Vector3f d = row[u] - c;  // NaN points fail the radius test
      if (d.squaredNorm() <= r2) sums.Add(d);
    }
  }
  return sums.Normal(min_neighbours);
}

// Per voxel of `keyed` (sorted voxel keys of `points`): the centroid, and the index of the member nearest to it.
void VoxelCentres(const std::vector<Eigen::Vector3f>& points, const std::vector<std::pair<uint64_t, uint32_t>>& keyed,
                  std::vector<Eigen::Vector3f>* centroids, std::vector<uint32_t>* central) {
  for (size_t begin = 0; begin < keyed.size();) {
    size_t end = begin;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (end < keyed.size() && keyed[end].first == keyed[begin].first) sum += points[keyed[end++].second].cast<double>();
    const Eigen::Vector3f mean = (sum / static_cast<double>(end - begin)).cast<float>();
    uint32_t best = keyed[begin].second;
    float best_d2 = std::numeric_limits<float>::infinity();
    for (size_t k = begin; k < end; ++k) {
      const float d2 = (points[keyed[k].second] - mean).squaredNorm();
      if (d2 < best_d2) best_d2 = d2, best = keyed[k].second;
    }
    centroids->push_back(mean);
    central->push_back(best);
    begin = end;
  }
}

// Keeps voxel centroid `centroid` with its normal `n`, oriented toward the sensor, when `n` is finite; counts the
// centroids dropped without a normal and the normals flipped.
void KeepWithNormal(const Eigen::Vector3f& centroid, Eigen::Vector3f n, PreparedScene* out) {
  if (!FiniteNormal(n)) {
    ++out->dropped_without_normal;
    return;
  }
  if (OrientTowardSensor(centroid, &n)) ++out->normals_flipped;
  out->cloud_S.points.push_back(centroid);
  out->cloud_S.normals.push_back(n);
}

// Organized cloud, pixel-window normals: crop -> voxel groups -> per voxel the centroid, with the normal at the
// member nearest to it.
void PreparePixelWindow(const PointCloud& cloud_S, const ScenePreparationParams& params, PreparedScene* out) {
  Clock::time_point t = Clock::now();
  const std::vector<int32_t> pixel = CropToRoi(cloud_S, params, &out->finite_points);
  std::vector<Eigen::Vector3f> kept;
  kept.reserve(pixel.size());
  for (const int32_t i : pixel) kept.push_back(cloud_S.points[i]);
  out->after_crop = static_cast<int64_t>(kept.size());
  out->crop_s = SecondsSince(t);
  if (kept.empty()) return;

  t = Clock::now();
  std::vector<Eigen::Vector3f> centroids;
  std::vector<int32_t> centre_pixel;
  if (params.voxel_size_m > 0.0) {
    std::vector<uint32_t> central;
    VoxelCentres(kept, SortedVoxelKeys(kept, params.voxel_size_m), &centroids, &central);
    for (const uint32_t k : central) centre_pixel.push_back(pixel[k]);
  } else {
    centroids = kept;
    centre_pixel = pixel;
  }
  out->after_subsampling = static_cast<int64_t>(centroids.size());
  out->subsample_s = SecondsSince(t);

  t = Clock::now();
  const double focal_px = OrganizedFocalPx(cloud_S);
  const double radius_m = params.voxel_size_m > 0.0 ? params.normal_radius_rel * params.voxel_size_m
                                                    : params.normal_radius_m;
  out->cloud_S.points.reserve(centroids.size());
  out->cloud_S.normals.reserve(centroids.size());
  for (size_t i = 0; i < centroids.size(); ++i) {
    KeepWithNormal(centroids[i],
                   focal_px > 0.0 ? PixelWindowNormal(cloud_S, centre_pixel[i], radius_m, focal_px,
                                                      params.normal_min_neighbours)
                                  : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()),
                   out);
  }
  out->normals_s = SecondsSince(t);
}

// PCA normal at `c` from the points within radius_m of it (`grid`: a PointGrid over `points` with cells of edge
// radius_m); NaN when fewer than min_neighbours. Not oriented. Deterministic: the neighbours are summed in the
// grid's order (by cell, then by index). `near` is scratch.
Eigen::Vector3f GridWindowNormal(const std::vector<Eigen::Vector3f>& points, const PointGrid& grid,
                                 const Eigen::Vector3f& c, double radius_m, int min_neighbours,
                                 std::vector<int32_t>* near) {
  near->clear();
  grid.RadiusSearch(c, static_cast<float>(radius_m), near);
  NeighbourSums sums;
  for (const int32_t j : *near) sums.Add(points[j] - c);
  return sums.Normal(min_neighbours);
}

// Unorganized cloud without normals (kAuto), voxel-window normals: the pixel-window path with a voxel grid where the
// pixel grid was. Per voxel of the cropped points the centroid, with the PCA normal at its most central member from
// the cropped points within normal_radius_rel voxels in 3D. Returns false (and leaves *out alone) when the cloud is
// not for it: fewer than voxel_window_min_points points in the median voxel (sparse: k neighbours), or at least
// voxel_normal_min_points (dense: each voxel's own points).
bool PrepareVoxelWindow(const PointCloud& kept, const ScenePreparationParams& params, PreparedScene* out) {
  Clock::time_point t = Clock::now();
  const std::vector<std::pair<uint64_t, uint32_t>> keyed = SortedVoxelKeys(kept.points, params.voxel_size_m);
  const uint32_t median = MedianCount(VoxelCounts(keyed));
  if (median < static_cast<uint32_t>(params.voxel_window_min_points) ||
      median >= static_cast<uint32_t>(params.voxel_normal_min_points)) {
    return false;
  }
  std::vector<Eigen::Vector3f> centroids;
  std::vector<uint32_t> central;
  VoxelCentres(kept.points, keyed, &centroids, &central);
  out->after_subsampling = static_cast<int64_t>(centroids.size());
  out->subsample_s = SecondsSince(t);

  t = Clock::now();
  const double radius_m = params.normal_radius_rel * params.voxel_size_m;
  const PointGrid grid(&kept.points, static_cast<float>(radius_m));
  std::vector<int32_t> near;
  out->cloud_S.points.reserve(centroids.size());
  out->cloud_S.normals.reserve(centroids.size());
  for (size_t i = 0; i < centroids.size(); ++i) {
    KeepWithNormal(centroids[i],
                   GridWindowNormal(kept.points, grid, kept.points[central[i]], radius_m, params.normal_min_neighbours,
                                    &near),
                   out);
  }
  out->normals_s = SecondsSince(t);
  return true;
}

// Integral-image normals of an organized cloud (NaN where undefined).
std::vector<Eigen::Vector3f> IntegralImageNormals(const PointCloud& cloud_S, const ScenePreparationParams& params) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr input(new pcl::PointCloud<pcl::PointXYZ>);
  input->width = static_cast<uint32_t>(cloud_S.width);
  input->height = static_cast<uint32_t>(cloud_S.height);
  input->is_dense = false;
  input->points.resize(cloud_S.points.size());
  for (size_t i = 0; i < cloud_S.points.size(); ++i) {
    input->points[i].getVector3fMap() = cloud_S.points[i];
  }
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> estimator;
  estimator.setNormalEstimationMethod(estimator.AVERAGE_3D_GRADIENT);
  estimator.setMaxDepthChangeFactor(params.integral_max_depth_change_factor);
  estimator.setNormalSmoothingSize(params.integral_smoothing_px);
  estimator.setDepthDependentSmoothing(true);
  estimator.setViewPoint(0.0f, 0.0f, 0.0f);
  estimator.setInputCloud(input);
  pcl::PointCloud<pcl::Normal> normals;
  estimator.compute(normals);
  std::vector<Eigen::Vector3f> out(cloud_S.points.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = normals.points[i].getNormalVector3fMap();
  return out;
}

// k-neighbour PCA normals of an unorganized finite cloud.
std::vector<Eigen::Vector3f> KNeighbourNormals(const PointCloud& cloud_S, const ScenePreparationParams& params) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr input(new pcl::PointCloud<pcl::PointXYZ>);
  input->points.resize(cloud_S.points.size());
  input->width = static_cast<uint32_t>(cloud_S.points.size());
  input->height = 1;
  input->is_dense = true;
  for (size_t i = 0; i < cloud_S.points.size(); ++i) input->points[i].getVector3fMap() = cloud_S.points[i];
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimator;
  estimator.setNumberOfThreads(params.num_threads <= 0 ? std::max(1u, std::thread::hardware_concurrency())
                                                       : static_cast<unsigned>(params.num_threads));
  estimator.setInputCloud(input);
  estimator.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  estimator.setKSearch(std::min<int>(params.normal_k_neighbours, static_cast<int>(cloud_S.points.size())));
  estimator.setViewPoint(0.0f, 0.0f, 0.0f);
  pcl::PointCloud<pcl::Normal> normals;
  estimator.compute(normals);
  std::vector<Eigen::Vector3f> out(cloud_S.points.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = normals.points[i].getNormalVector3fMap();
  return out;
}

absl::Status Validate(const PointCloud& cloud_S, const ScenePreparationParams& params) {
  if (cloud_S.empty()) return absl::InvalidArgumentError("scene cloud is empty");
  if (!cloud_S.normals.empty() && cloud_S.normals.size() != cloud_S.points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("scene cloud has ", cloud_S.normals.size(), " normals for ",
                                                   cloud_S.points.size(), " points"));
  }
  if (!params.X_WS.matrix().allFinite()) return absl::InvalidArgumentError("X_WS is not finite");
  if (!std::isfinite(params.voxel_size_m) || params.voxel_size_m < 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("voxel_size_m = ", params.voxel_size_m, " must be >= 0 (0 = no subsampling)"));
  }
  if (params.voxel_size_m > 0.0 && params.voxel_size_m < 1e-5) {
    return absl::InvalidArgumentError(absl::StrCat("voxel_size_m = ", params.voxel_size_m,
                                                   " is below 0.01 mm; is the value in millimetres?"));
  }
  if (params.normal_k_neighbours < 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("normal_k_neighbours = ", params.normal_k_neighbours, " must be >= 3"));
  }
  if (!(params.integral_smoothing_px > 0.0f) || !(params.integral_max_depth_change_factor > 0.0f)) {
    return absl::InvalidArgumentError("integral-image smoothing and max depth change factor must be positive");
  }
  if (params.roi_W.has_value()) {
    if (params.roi_W->isEmpty() || !params.roi_W->min().allFinite() || !params.roi_W->max().allFinite()) {
      return absl::InvalidArgumentError("roi_W is empty or not finite; give min < max in world metres");
    }
  }
  if (params.roi_S.has_value()) {
    if (params.roi_S->isEmpty() || !params.roi_S->min().allFinite() || !params.roi_S->max().allFinite()) {
      return absl::InvalidArgumentError("roi_S is empty or not finite; give min < max in sensor metres");
    }
  }
  if ((params.normal_method == NormalMethod::kIntegralImage || params.normal_method == NormalMethod::kPixelWindow) &&
      !cloud_S.organized()) {
    return absl::InvalidArgumentError(
        "integral-image and pixel-window normals need an organized cloud (from a depth image); use k-neighbour "
        "normals");
  }
  if (!(params.normal_radius_rel > 0.0) || !(params.normal_radius_m > 0.0) || params.normal_min_neighbours < 3) {
    return absl::InvalidArgumentError("normal_radius_rel and normal_radius_m must be positive, normal_min_neighbours >= 3");
  }
  return absl::OkStatus();
}

// Steps 1 and 2 of PrepareScene off the pixel-window path: integral-image normals on the full organized image when
// `integral`, then the crop to the ROI dropping non-finite points; with carry_normals the kept points keep their
// normal (integral, else the file's), unit length and turned toward the sensor.
PointCloud CropCarryingNormals(const PointCloud& cloud_S, const ScenePreparationParams& params, bool integral,
                               bool carry_normals, PreparedScene* out) {
  std::vector<Eigen::Vector3f> organized_normals;
  if (integral) {
    const Clock::time_point t = Clock::now();
    organized_normals = IntegralImageNormals(cloud_S, params);
    out->normals_s += SecondsSince(t);
  }
  const Clock::time_point crop_start = Clock::now();
  PointCloud kept;
  kept.points.reserve(cloud_S.size());
  if (carry_normals) kept.normals.reserve(cloud_S.size());
  const std::vector<int32_t> kept_index = CropToRoi(cloud_S, params, &out->finite_points);
  for (const int32_t i : kept_index) {
    const Eigen::Vector3f& p_S = cloud_S.points[i];
    kept.points.push_back(p_S);
    if (carry_normals) {
      Eigen::Vector3f n_S = integral ? organized_normals[i] : cloud_S.normals[i];
      if (FiniteNormal(n_S)) {
        n_S.normalize();
        if (OrientTowardSensor(p_S, &n_S)) ++out->normals_flipped;
      }
      kept.normals.push_back(n_S);
    }
  }
  out->after_crop = static_cast<int64_t>(kept.size());
  out->crop_s = SecondsSince(crop_start);
  return kept;
}

// Step 3: voxel subsampling of *kept (normals averaged when carried). A dense cloud without normals (many points per
// voxel, e.g. a high-resolution scanner) gets each voxel's PCA normal from its own points instead of k neighbours
// among the voxel centroids, which blur edges. Returns whether the voxels gave the normals.
bool SubsampleKept(const ScenePreparationParams& params, bool carry_normals, PointCloud* kept, PreparedScene* out) {
  if (!(params.voxel_size_m > 0.0)) return false;
  const Clock::time_point t = Clock::now();
  bool voxel_normals = false;
  if (!carry_normals && params.normal_method == NormalMethod::kAuto) {
    PointCloud dense;
    voxel_normals = VoxelSubsampleWithPcaNormals(*kept, params.voxel_size_m, params.voxel_normal_min_points, &dense);
    if (voxel_normals) {
      *kept = std::move(dense);
      for (size_t i = 0; i < kept->size(); ++i) {
        if (FiniteNormal(kept->normals[i]) && OrientTowardSensor(kept->points[i], &kept->normals[i])) {
          ++out->normals_flipped;
        }
      }
    }
  }
  if (!voxel_normals) *kept = VoxelSubsample(*kept, params.voxel_size_m);
  out->subsample_s = SecondsSince(t);
  return voxel_normals;
}

// Step 4: k-neighbour PCA normals of the subsampled unorganized cloud, turned toward the sensor.
void EstimateKNeighbourNormals(const ScenePreparationParams& params, PointCloud* kept, PreparedScene* out) {
  const Clock::time_point t = Clock::now();
  kept->normals = KNeighbourNormals(*kept, params);
  for (size_t i = 0; i < kept->size(); ++i) {
    if (FiniteNormal(kept->normals[i]) && OrientTowardSensor(kept->points[i], &kept->normals[i])) {
      ++out->normals_flipped;
    }
  }
  out->normals_s += SecondsSince(t);
}

// Step 5: the points of `kept` with a finite normal (normalised) into out->cloud_S; the others counted as dropped.
void KeepPointsWithNormals(const PointCloud& kept, PreparedScene* out) {
  out->cloud_S.points.reserve(kept.size());
  out->cloud_S.normals.reserve(kept.size());
  for (size_t i = 0; i < kept.size(); ++i) {
    if (!FiniteNormal(kept.normals[i])) {
      ++out->dropped_without_normal;
      continue;
    }
    out->cloud_S.points.push_back(kept.points[i]);
    out->cloud_S.normals.push_back(kept.normals[i].normalized());
  }
}

}  // namespace

absl::StatusOr<PreparedScene> PrepareScene(const PointCloud& cloud_S, const ScenePreparationParams& params) {
  const Clock::time_point start = Clock::now();
  if (absl::Status status = Validate(cloud_S, params); !status.ok()) return status;
  PreparedScene out;
  out.input_points = static_cast<int64_t>(cloud_S.size());

  if (cloud_S.organized() &&
      (params.normal_method == NormalMethod::kAuto || params.normal_method == NormalMethod::kPixelWindow)) {
    PreparePixelWindow(cloud_S, params, &out);
    if (out.finite_points == 0) return absl::InvalidArgumentError("scene cloud has no finite point");
    out.total_s = SecondsSince(start);
    return out;
  }
  const bool integral = cloud_S.organized() && params.normal_method == NormalMethod::kIntegralImage;
  const bool keep_file_normals =
      !integral && params.normal_method == NormalMethod::kAuto && cloud_S.has_normals();
  out.used_integral_image = integral;
  const bool carry_normals = integral || keep_file_normals;

  // 1.-2. Normals of the full organized image (integral), then the crop (with the normals that travel along).
  PointCloud kept = CropCarryingNormals(cloud_S, params, integral, carry_normals, &out);
  if (out.finite_points == 0) return absl::InvalidArgumentError("scene cloud has no finite point");
  if (kept.empty()) {
    out.total_s = SecondsSince(start);
    return out;  // nothing in the ROI is a valid (empty) answer: the bin may be empty
  }
  // 3.-4. A cloud of scanner density without normals: voxel-window normals, as the organized path.
  if (!carry_normals && params.normal_method == NormalMethod::kAuto && params.voxel_size_m > 0.0 &&
      PrepareVoxelWindow(kept, params, &out)) {
    out.total_s = SecondsSince(start);
    return out;
  }
  // 3. Voxel subsampling; 4. k-neighbour PCA normals where none travelled along or came from the voxels.
  const bool voxel_normals = SubsampleKept(params, carry_normals, &kept, &out);
  out.after_subsampling = static_cast<int64_t>(kept.size());
  if (!carry_normals && !voxel_normals) EstimateKNeighbourNormals(params, &kept, &out);
  // 5. Keep the points with a normal.
  KeepPointsWithNormals(kept, &out);
  out.total_s = SecondsSince(start);
  return out;
}

}  // namespace binpick
