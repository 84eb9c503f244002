#include "engine/teach/part_teaching.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "absl/strings/str_cat.h"
#include "engine/common/stopwatch.h"

namespace binpick {
namespace {

void AppendCloud(const PointCloud& more, PointCloud* cloud) {
  cloud->points.insert(cloud->points.end(), more.points.begin(), more.points.end());
  cloud->normals.insert(cloud->normals.end(), more.normals.begin(), more.normals.end());
}

// Outliers removed, then one point per voxel (mean position, mean normal renormalised; voxels whose normals
// cancel out, the two faces of a thin wall, are dropped).
PointCloud CleanAndResample(const PointCloud& cloud, const TeachParams& params, int64_t* outliers) {
  auto pcl_cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointNormal q;
    q.getVector3fMap() = cloud.points[i];
    q.getNormalVector3fMap() = cloud.normals[i];
    pcl_cloud->push_back(q);
  }
  auto inliers = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  pcl::StatisticalOutlierRemoval<pcl::PointNormal> sor;
  sor.setInputCloud(pcl_cloud);
  sor.setMeanK(params.outlier_neighbours);
  sor.setStddevMulThresh(params.outlier_stddev);
  sor.filter(*inliers);
  *outliers = static_cast<int64_t>(pcl_cloud->size() - inliers->size());
  pcl::PointCloud<pcl::PointNormal> voxels;
  pcl::VoxelGrid<pcl::PointNormal> grid;
  grid.setInputCloud(inliers);
  const float leaf = static_cast<float>(params.resample_m);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(voxels);
  PointCloud out;
  for (const pcl::PointNormal& q : voxels) {
    const Eigen::Vector3f n = q.getNormalVector3fMap();
    if (!(n.norm() > 0.5f) || !q.getVector3fMap().allFinite()) continue;
    out.points.push_back(q.getVector3fMap());
    out.normals.push_back(n.normalized());
  }
  return out;
}

absl::Status CheckScans(const std::vector<TeachScan>& scans, const TeachParams& params) {
  if (scans.empty() || static_cast<int>(scans.size()) > params.max_scans) {
    return absl::InvalidArgumentError(
        absl::StrCat("teaching takes 1 to ", params.max_scans, " scans, got ", scans.size()));
  }
  for (const TeachScan& s : scans) {
    if (s.X_WS.has_value() != scans[0].X_WS.has_value()) {
      return absl::InvalidArgumentError("sensor poses must be given for every scan or for none (" + s.name +
                                        (s.X_WS ? " has one" : " has none") + ")");
    }
    if (s.X_WS && !s.X_WS->matrix().allFinite()) {
      return absl::InvalidArgumentError("the sensor pose of " + s.name + " is not finite");
    }
  }
  return absl::OkStatus();
}

std::string ScanName(const TeachScan& s, size_t k) {
  return absl::StrCat("scan ", k + 1, s.name.empty() ? "" : " (" + s.name + ")");
}

// Segments every scan (the first error stops).
absl::StatusOr<std::vector<SegmentedScan>> SegmentAll(const std::vector<TeachScan>& scans, const TeachParams& params,
                                                      TaughtPart* out) {
  std::vector<SegmentedScan> segmented;
  for (size_t k = 0; k < scans.size(); ++k) {
    absl::StatusOr<SegmentedScan> s = SegmentPartInScan(scans[k].cloud_S, params.segmentation, ScanName(scans[k], k));
    if (!s.ok()) return s.status();
    TaughtScan t;
    t.name = scans[k].name;
    t.input_points = s->input_points;
    t.prepared_points = s->prepared_points;
    t.support_points = s->support_points;
    t.part_points = static_cast<int64_t>(s->part_S.size());
    t.support_planes = s->support_planes;
    t.clusters = s->clusters;
    t.attached_clusters = s->attached_clusters;
    t.attached_points = s->attached_points;
    out->scans.push_back(t);
    segmented.push_back(std::move(*s));
  }
  return segmented;
}

// Every scan's part points in O (at out->scans[k].X_OS), merged, leaving out scan `skip` (-1: none).
PointCloud MergedInO(const std::vector<SegmentedScan>& segmented, const TaughtPart& out, int skip) {
  PointCloud merged;
  for (size_t k = 0; k < segmented.size(); ++k) {
    if (static_cast<int>(k) != skip) AppendCloud(TransformCloud(segmented[k].part_S, out.scans[k].X_OS), &merged);
  }
  return merged;
}

void SetAlignment(const ScanAlignment& a, TaughtScan* t) {
  t->X_OS = a.X_OS, t->overlap = a.overlap, t->icp_rms_m = a.rms_m;
  t->free_space_violation = a.free_space_violation, t->support_contact = a.support_contact;
  t->covisible_overlap = a.covisible_overlap, t->covisible_share = a.covisible_share;
}

// Without sensor poses, from 3 scans on: each scan after the first refined against all the others
// (RefineAgainstAll), so the scans aligned before the part was turned over are held by that scan too.
absl::Status RefineJointly(const std::vector<SegmentedScan>& segmented, const TeachParams& params, TaughtPart* out) {
  for (size_t k = 1; k < segmented.size(); ++k) {
    std::vector<SeenView> others;
    for (size_t j = 0; j < segmented.size(); ++j) {
      if (j != k) others.push_back({&segmented[j], out->scans[j].X_OS});
    }
    TaughtScan& t = out->scans[k];
    ScanAlignment current;
    current.X_OS = t.X_OS, current.overlap = t.overlap, current.rms_m = t.icp_rms_m;
    current.free_space_violation = t.free_space_violation, current.support_contact = t.support_contact;
    current.covisible_overlap = t.covisible_overlap, current.covisible_share = t.covisible_share;
    absl::StatusOr<ScanAlignment> a = RefineAgainstAll(MergedInO(segmented, *out, static_cast<int>(k)), segmented[k],
                                                       others, current, params.alignment);
    if (!a.ok()) return a.status();
    SetAlignment(*a, &t);
  }
  return absl::OkStatus();
}

// Puts every scan's part points into O; returns them merged (not yet cleaned).
absl::StatusOr<PointCloud> AlignAll(const std::vector<TeachScan>& scans, const std::vector<SegmentedScan>& segmented,
                                    const TeachParams& params, TaughtPart* out) {
  const bool by_pose = scans[0].X_WS.has_value();
  PointCloud reference_O = TransformCloud(segmented[0].part_S, by_pose ? *scans[0].X_WS : Eigen::Isometry3d::Identity());
  out->scans[0].X_OS = by_pose ? *scans[0].X_WS : Eigen::Isometry3d::Identity();
  out->scans[0].by_sensor_pose = by_pose;
  std::vector<SeenView> earlier{{&segmented[0], out->scans[0].X_OS}};
  for (size_t k = 1; k < scans.size(); ++k) {
    absl::StatusOr<ScanAlignment> a =
        by_pose ? RefineScanAlignment(reference_O, segmented[k], earlier, *scans[k].X_WS, params.alignment)
                : AlignScanByPpf(reference_O, segmented[k], earlier, params.alignment, ScanName(scans[k], k));
    if (!a.ok()) return a.status();
    TaughtScan& t = out->scans[k];
    SetAlignment(*a, &t);
    t.by_sensor_pose = by_pose;
    if (by_pose && (a->covisible_overlap < params.alignment.min_covisible_overlap ||
                    a->covisible_share < params.alignment.min_covisible_share)) {
      out->warnings.push_back(absl::StrCat(
          ScanName(scans[k], k), " agrees with the scans before it only at ", std::round(a->covisible_overlap * 100.0),
          " % of the ", std::round(a->covisible_share * 100.0), " % of its points they could see too: its sensor pose "
          "was kept unchecked"));
    }
    AppendCloud(TransformCloud(segmented[k].part_S, a->X_OS), &reference_O);
    earlier.push_back({&segmented[k], a->X_OS});
  }
  if (by_pose || scans.size() < 3 || !params.joint_refinement) return reference_O;
  if (absl::Status s = RefineJointly(segmented, params, out); !s.ok()) return s;
  return MergedInO(segmented, *out, -1);
}

void AddCoverageWarnings(const TeachParams& params, TaughtPart* out) {
  for (const std::string& side : out->coverage.unseen_sides) {
    out->warnings.push_back("side " + side + " of O was (almost) never seen: its surface is Poisson's guess");
  }
  if (out->coverage.seen_share < params.min_coverage) {
    out->warnings.push_back(absl::StrCat(
        "only ", std::round(out->coverage.seen_share * 100.0), " % of the surface was seen (", 
        std::round(params.min_coverage * 100.0), " % wanted): the acceptance test predicts visibility from the "
        "guessed sides too, so detections of the part lying on an unseen side are not meaningful; scan it from "
        "the other faces (turn it over)"));
  }
}

// The 2D template from the first scan's support (in O), or the warning why there is none.
void AddTemplate2d(const TeachScan& first, const SegmentedScan& segmented, const TeachParams& params, TaughtPart* out) {
  if (!first.X_WS || !segmented.support_plane_S) {
    out->warnings.push_back(first.X_WS ? "no 2D template: the first scan shows no support plane"
                                       : "no 2D template: without sensor poses O is the first scan's sensor frame, "
                                         "whose Z axis is its viewing direction, not the support's normal (the "
                                         "surface's silhouette along it is a tilted view); teach with --sensor-poses "
                                         "to pick this part in 2D images");
    return;
  }
  absl::StatusOr<PartTemplate2d> t =
      TeachTemplate2d(out->mesh_O, out->merged_O, PlaneInO(*segmented.support_plane_S, *first.X_WS), params.template_2d);
  if (t.ok()) {
    out->template_2d = std::move(*t);
  } else {
    out->warnings.push_back(std::string(t.status().message()));
  }
}

}  // namespace

absl::StatusOr<TaughtPart> TeachPartFromScans(const std::vector<TeachScan>& scans, const TeachParams& params) {
  const auto t0 = StageClock::now();
  if (absl::Status s = CheckScans(scans, params); !s.ok()) return s;
  TaughtPart out;
  absl::StatusOr<std::vector<SegmentedScan>> segmented = SegmentAll(scans, params, &out);
  if (!segmented.ok()) return segmented.status();
  absl::StatusOr<PointCloud> merged = AlignAll(scans, *segmented, params, &out);
  if (!merged.ok()) return merged.status();
  out.frame_O = scans[0].X_WS ? "the first scan's world frame W (O = W, as its sensor pose X_WS says)"
                              : "the first scan's sensor frame S (O = S of " + ScanName(scans[0], 0) + ")";
  out.merged_points_before_cleaning = static_cast<int64_t>(merged->size());
  out.merged_O = CleanAndResample(*merged, params, &out.outliers_removed);
  absl::StatusOr<TriangleMesh> mesh = ReconstructSurface(out.merged_O, params.surface);
  if (!mesh.ok()) return mesh.status();
  out.mesh_O = std::move(*mesh);
  absl::StatusOr<SurfaceFidelity> fidelity = MeasureSurfaceFidelity(out.merged_O, out.mesh_O, params.surface.max_probe_m);
  if (!fidelity.ok()) return fidelity.status();
  out.fidelity = *fidelity;
  out.coverage = MeasureTeachCoverage(out.mesh_O, out.merged_O, params.seen_distance_m);
  out.symmetry = EstimateSymmetry(out.merged_O, params.seen_distance_m);
  AddCoverageWarnings(params, &out);
  if (params.surface.trim_distance_m > 0.0) {
    out.mesh_O = TrimToSeenSurface(out.mesh_O, out.merged_O, params.surface.trim_distance_m, &out.trimmed_area_share);
  }
  if (out.trimmed_area_share > 0.0) {
    out.warnings.push_back(absl::StrCat(
        "the stored surface is open where the part was never seen (", std::round(out.trimmed_area_share * 100.0),
        " % of the closed reconstruction removed): gripper collision with those sides is not checked"));
  }
  AddTemplate2d(scans[0], (*segmented)[0], params, &out);
  out.seconds = SecondsSince(t0);
  return out;
}

}  // namespace binpick
