// Segmenting the part in one teach scan: the pieces of a scan split at a thin place are kept together, a small
// object put apart is dropped, a second object of comparable size is refused.
#include "engine/teach/scan_segmentation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "engine/common/percentile.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/teach_scan_render.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The elbow on the table (and `others` beside it, W), seen from 50 deg elevation as a teach scan.
PointCloud ElbowScan(const std::vector<std::pair<TriangleMesh, Eigen::Isometry3d>>& others = {}) {
  const TriangleMesh elbow = testing_parts::Elbow();
  TriangleMesh all = elbow;
  std::vector<Eigen::Isometry3d> X_WO{RestOnTable(elbow, Eigen::Matrix3d::Identity())};
  // One mesh for all: the others' vertices put into the elbow's frame, so one instance renders everything.
  for (const auto& [mesh, X_WM] : others) {
    const Eigen::Isometry3d X_OM = X_WO[0].inverse() * X_WM;
    const int32_t base = static_cast<int32_t>(all.vertices.size());
    for (const Eigen::Vector3d& v : mesh.vertices) all.vertices.push_back(X_OM * v);
    for (const auto& t : mesh.triangles) all.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  absl::StatusOr<PointCloud> cloud =
      RenderTeachScan(all, X_WO, LookAtOrigin(0.5, 50.0 * kDeg, 30.0 * kDeg), PinholeCamera{}, {}, 3);
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  return cloud.ok() ? *cloud : PointCloud{};
}

// A sparse scan (or a model file) splits into pieces at its thin places: the pieces that come within 1.5 cluster
// gaps of the largest are the part too (the opencv-doc parasaurolophus lost 16 % of its points when only the
// largest was kept).
TEST(ScanSegmentation, KeepsThePiecesOfAPartSplitByAGapNarrowerThanOneAndAHalfClusterGaps) {
  const PointCloud whole = ElbowScan();
  absl::StatusOr<SegmentedScan> reference = SegmentPartInScan(whole, {}, "whole");
  ASSERT_TRUE(reference.ok()) << reference.status();
  EXPECT_EQ(reference->clusters, 1);
  // A 5.5 mm wide cut across the part (the points set invalid), wider than the 5 mm cluster gap.
  std::vector<double> x;
  for (const Eigen::Vector3f& p : reference->part_S.points) x.push_back(p.x());
  const double x_cut = Percentile(x, 0.5);
  PointCloud cut = whole;
  for (Eigen::Vector3f& p : cut.points) {
    if (std::abs(p.x() - x_cut) < 0.00275) p.setConstant(std::numeric_limits<float>::quiet_NaN());
  }
  size_t outside_cut = 0;
  for (const double xi : x) outside_cut += std::abs(xi - x_cut) >= 0.00275 ? 1 : 0;
  absl::StatusOr<SegmentedScan> split = SegmentPartInScan(cut, {}, "cut");
  ASSERT_TRUE(split.ok()) << split.status();
  EXPECT_GE(split->clusters, 2);  // the cut did split the part
  EXPECT_GE(split->attached_clusters, 1);
  // Every piece kept (the points the cut left, up to the voxels the cut changed), nothing of the part's size left.
  EXPECT_GT(static_cast<double>(split->part_S.size()), 0.95 * static_cast<double>(outside_cut));
  EXPECT_LT(split->second_cluster_points, 150);
}

TEST(ScanSegmentation, DropsASmallObjectPutApartAndRefusesALargeOne) {
  const TriangleMesh small = MakeBoxMesh(Eigen::Vector3d(0.015, 0.015, 0.01));
  const TriangleMesh large = testing_parts::Elbow();
  const PointCloud alone = ElbowScan();
  absl::StatusOr<SegmentedScan> reference = SegmentPartInScan(alone, {}, "alone");
  ASSERT_TRUE(reference.ok()) << reference.status();
  Eigen::Isometry3d X_WM = RestOnTable(small, Eigen::Matrix3d::Identity());
  X_WM.translation().x() += 0.09;  // the elbow's bounds reach 55 mm from its centre at most
  absl::StatusOr<SegmentedScan> with_small = SegmentPartInScan(ElbowScan({{small, X_WM}}), {}, "with a screw");
  ASSERT_TRUE(with_small.ok()) << with_small.status();
  EXPECT_GT(with_small->second_cluster_points, 0);
  EXPECT_EQ(with_small->attached_clusters, 0);
  EXPECT_LT(std::abs(static_cast<double>(with_small->part_S.size()) - static_cast<double>(reference->part_S.size())),
            0.05 * static_cast<double>(reference->part_S.size()));
  Eigen::Isometry3d X_WL = RestOnTable(large, Eigen::Matrix3d::Identity());
  X_WL.translation().x() += 0.14;
  absl::StatusOr<SegmentedScan> with_large = SegmentPartInScan(ElbowScan({{large, X_WL}}), {}, "with another");
  EXPECT_EQ(with_large.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(with_large.status().message().find("two objects"), std::string::npos) << with_large.status();
}

}  // namespace
}  // namespace binpick
