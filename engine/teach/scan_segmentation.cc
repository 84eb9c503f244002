#include "engine/teach/scan_segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/cloud/scene_preparation.h"
#include "engine/common/percentile.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {
namespace {

// The prepared points split at the support planes: *off_support gets those farther than clearance in front of
// every plane (and inside the box, when one is given), *support those within clearance of a plane or behind it.
void SplitAtSupport(const PointCloud& cloud_S, const std::vector<Eigen::Hyperplane<double, 3>>& planes,
                    const ScanSegmentationParams& params, PointCloud* off_support, PointCloud* support) {
  for (size_t i = 0; i < cloud_S.size(); ++i) {
    const Eigen::Vector3d p = cloud_S.points[i].cast<double>();
    bool on_support = false;
    for (const auto& plane : planes) on_support = on_support || plane.signedDistance(p) < params.plane_clearance_m;
    PointCloud* to = on_support ? support : (params.box_S && !params.box_S->contains(p)) ? nullptr : off_support;
    if (to == nullptr) continue;
    to->points.push_back(cloud_S.points[i]);
    to->normals.push_back(cloud_S.normals[i]);
  }
}

// Euclidean clusters of `cloud` (point indices), largest first (ties: the one with the lowest first index).
std::vector<std::vector<int32_t>> EuclideanClusters(const PointCloud& cloud, double gap_m) {
  const PointGrid grid(&cloud.points, static_cast<float>(gap_m));
  std::vector<uint8_t> seen(cloud.size(), 0);
  std::vector<std::vector<int32_t>> clusters;
  std::vector<int32_t> neighbours;
  for (size_t seed = 0; seed < cloud.size(); ++seed) {
    if (seen[seed]) continue;
    std::vector<int32_t> cluster{static_cast<int32_t>(seed)};
    seen[seed] = 1;
    for (size_t k = 0; k < cluster.size(); ++k) {
      neighbours.clear();
      grid.RadiusSearch(cloud.points[cluster[k]], static_cast<float>(gap_m), &neighbours);
      for (const int32_t j : neighbours) {
        if (!seen[j]) seen[j] = 1, cluster.push_back(j);
      }
    }
    clusters.push_back(std::move(cluster));
  }
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return clusters;
}

// The clusters after the first (the largest) with at least min_points that come within attach_m of it: their
// indices into `clusters`.
std::vector<size_t> ClustersTouchingTheLargest(const PointCloud& cloud, const std::vector<std::vector<int32_t>>& clusters,
                                               double attach_m, size_t min_points) {
  std::vector<Eigen::Vector3f> largest;
  for (const int32_t i : clusters[0]) largest.push_back(cloud.points[i]);
  const PointGrid grid(&largest, static_cast<float>(attach_m));
  std::vector<size_t> touching;
  for (size_t c = 1; c < clusters.size() && clusters[c].size() >= min_points; ++c) {
    const bool touches = std::any_of(clusters[c].begin(), clusters[c].end(), [&](int32_t i) {
      return grid.Nearest(cloud.points[i], static_cast<float>(attach_m)) >= 0;
    });
    if (touches) touching.push_back(c);
  }
  return touching;
}

// Median distance from a point to its nearest neighbour (over an even stride of at most 2000 points), capped at
// 20 mm.
double MedianSpacing(const PointCloud& cloud) {
  constexpr float kCap = 0.02f;
  const PointGrid grid(&cloud.points, kCap);
  const size_t stride = std::max<size_t>(1, cloud.size() / 2000);
  std::vector<double> spacing;
  std::vector<int32_t> near;
  for (size_t i = 0; i < cloud.size(); i += stride) {
    near.clear();
    grid.RadiusSearch(cloud.points[i], kCap, &near);
    float best = kCap;
    for (const int32_t j : near) {
      if (static_cast<size_t>(j) != i) best = std::min(best, (cloud.points[j] - cloud.points[i]).norm());
    }
    spacing.push_back(best);
  }
  return Percentile(spacing, 0.5);
}

// Share of the cloud's own normals that face its sensor (the origin of S): about 1 for a scan from one view, far
// less for a cloud merged from all around (a model file, a scan merged by other software).
double ShareFacingSensor(const PointCloud& cloud_S) {
  int64_t finite = 0, facing = 0;
  for (size_t i = 0; i < cloud_S.size(); ++i) {
    if (!cloud_S.points[i].allFinite() || !cloud_S.normals[i].allFinite()) continue;
    ++finite;
    facing += cloud_S.normals[i].dot(-cloud_S.points[i]) > 0.0f ? 1 : 0;
  }
  return finite == 0 ? 1.0 : static_cast<double>(facing) / static_cast<double>(finite);
}

// PrepareScene turns every normal toward the sensor, right for a scan from one view; a cloud that carries its own
// outward normals all around the part gets them back: each prepared normal is turned to agree with the nearest
// input point's.
void RestoreOwnOrientation(const PointCloud& cloud_S, double radius_m, PointCloud* prepared_S) {
  PointCloud finite;
  for (size_t i = 0; i < cloud_S.size(); ++i) {
    if (cloud_S.points[i].allFinite() && cloud_S.normals[i].allFinite()) {
      finite.points.push_back(cloud_S.points[i]);
      finite.normals.push_back(cloud_S.normals[i]);
    }
  }
  const PointGrid grid(&finite.points, static_cast<float>(radius_m));
  for (size_t i = 0; i < prepared_S->size(); ++i) {
    const int32_t j = grid.Nearest(prepared_S->points[i], static_cast<float>(radius_m));
    if (j >= 0 && finite.normals[j].dot(prepared_S->normals[i]) < 0.0f) prepared_S->normals[i] *= -1.0f;
  }
}

absl::StatusOr<PointCloud> PreparedWithNormals(const PointCloud& cloud_S, const ScanSegmentationParams& params,
                                               const std::string& what, SegmentedScan* out) {
  for (const Eigen::Vector3f& p : cloud_S.points) out->input_points += p.allFinite() ? 1 : 0;
  if (out->input_points == 0) {
    return absl::InvalidArgumentError(absl::StrCat(what, " is empty: it has no finite point. Scan the part again."));
  }
  ScenePreparationParams prep;
  prep.voxel_size_m = params.voxel_m;
  absl::StatusOr<PreparedScene> prepared = PrepareScene(cloud_S, prep);
  if (!prepared.ok()) return absl::InvalidArgumentError(absl::StrCat(what, ": ", prepared.status().message()));
  out->prepared_points = static_cast<int64_t>(prepared->cloud_S.size());
  out->own_normals = cloud_S.has_normals() && ShareFacingSensor(cloud_S) < params.single_view_facing_share;
  if (out->own_normals) RestoreOwnOrientation(cloud_S, 4.0 * params.voxel_m, &prepared->cloud_S);
  return std::move(prepared->cloud_S);
}

}  // namespace

absl::StatusOr<SegmentedScan> SegmentPartInScan(const PointCloud& cloud_S, const ScanSegmentationParams& params,
                                                const std::string& what) {
  if (!(params.voxel_m > 0.0) || !(params.cluster_gap_m > 0.0) || params.min_part_points < 1) {
    return absl::InvalidArgumentError("scan segmentation: voxel_m, cluster_gap_m and min_part_points must be > 0");
  }
  SegmentedScan out;
  absl::StatusOr<PointCloud> prepared = PreparedWithNormals(cloud_S, params, what, &out);
  if (!prepared.ok()) return prepared.status();
  const std::vector<Eigen::Hyperplane<double, 3>> planes = EstimateSupportPlanes_S(*prepared, params.support);
  out.support_planes = static_cast<int>(planes.size());
  if (!planes.empty()) out.support_plane_S = planes[0];
  PointCloud off_support;
  SplitAtSupport(*prepared, planes, params, &off_support, &out.support_S);
  out.support_points = static_cast<int64_t>(out.support_S.size());
  const double gap_m = std::max(params.cluster_gap_m, params.gap_per_spacing * MedianSpacing(off_support));
  const std::vector<std::vector<int32_t>> clusters = EuclideanClusters(off_support, gap_m);
  for (const auto& c : clusters) out.clusters += static_cast<int>(c.size()) >= params.min_part_points ? 1 : 0;
  if (clusters.empty() || static_cast<int>(clusters[0].size()) < params.min_part_points) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, " shows no part: ", out.prepared_points, " points, ", out.support_points, " of them on ",
        out.support_planes, " support plane(s), largest object left ", clusters.empty() ? 0 : clusters[0].size(),
        " points (at least ", params.min_part_points, " needed). Check the units and that the part is in view."));
  }
  std::vector<size_t> kept{0};
  const size_t attach_min_points = static_cast<size_t>(std::ceil(params.attach_min_share * clusters[0].size()));
  for (const size_t c : ClustersTouchingTheLargest(off_support, clusters, params.attach_gaps * gap_m, attach_min_points)) {
    kept.push_back(c);
    ++out.attached_clusters;
    out.attached_points += static_cast<int64_t>(clusters[c].size());
  }
  for (size_t c = 1; c < clusters.size() && out.second_cluster_points == 0; ++c) {
    if (std::find(kept.begin(), kept.end(), c) == kept.end()) out.second_cluster_points = clusters[c].size();
  }
  if (out.second_cluster_points >= params.min_part_points &&
      out.second_cluster_points >= params.second_object_share * static_cast<double>(clusters[0].size())) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, " shows two objects (", clusters[0].size(), " and ", out.second_cluster_points,
        " points, more than ", std::round(params.attach_gaps * gap_m * 1e4) / 10.0, " mm apart): put the part alone on the support, or give "
        "a box around it."));
  }
  for (const size_t c : kept) {
    for (const int32_t i : clusters[c]) {
      out.part_S.points.push_back(off_support.points[i]);
      out.part_S.normals.push_back(off_support.normals[i]);
    }
  }
  out.seen_S = std::move(off_support);
  return out;
}

}  // namespace binpick
