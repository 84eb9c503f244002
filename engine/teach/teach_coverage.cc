#include "engine/teach/teach_coverage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "engine/recognition3d/point_grid.h"

namespace binpick {
namespace {

const char* const kSideNames[6] = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};

Eigen::Vector3d SideAxis(int side) {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  a[side / 2] = side % 2 == 0 ? 1.0 : -1.0;
  return a;
}

// Share of cloud_O's points that the turn by angle_rad about (axis through centre) maps within distance of a point.
double SelfMatchShare(const PointCloud& cloud_O, const PointGrid& grid, const Eigen::Vector3d& centre,
                      const Eigen::Vector3d& axis, double angle_rad, double distance_m) {
  const Eigen::Isometry3f X = (Eigen::Translation3d(centre) * Eigen::AngleAxisd(angle_rad, axis) *
                               Eigen::Translation3d(-centre)).cast<float>();
  int64_t near = 0;
  for (const Eigen::Vector3f& p : cloud_O.points) near += grid.Nearest(X * p, static_cast<float>(distance_m)) >= 0;
  return static_cast<double>(near) / static_cast<double>(std::max<size_t>(1, cloud_O.size()));
}

std::string AxisText(const Eigen::Vector3d& a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.2f, %.2f, %.2f)", a.x(), a.y(), a.z());
  return buf;
}

// The strongest symmetry about one axis: order 0 = continuous, 1 = none, else N-fold.
int OrderAbout(const PointCloud& cloud_O, const PointGrid& grid, const Eigen::Vector3d& centre,
               const Eigen::Vector3d& axis, double distance_m, double share) {
  bool continuous = true;
  for (const double deg : {20.0, 45.0, 90.0}) {
    continuous = continuous && SelfMatchShare(cloud_O, grid, centre, axis, deg * M_PI / 180.0, distance_m) >= share;
  }
  if (continuous) return 0;
  for (const int n : {6, 4, 3, 2}) {
    if (SelfMatchShare(cloud_O, grid, centre, axis, 2.0 * M_PI / n, distance_m) >= share) return n;
  }
  return 1;
}

}  // namespace

TeachCoverage MeasureTeachCoverage(const TriangleMesh& mesh_O, const PointCloud& cloud_O, double seen_distance_m) {
  TeachCoverage out;
  const PointGrid grid(&cloud_O.points, static_cast<float>(seen_distance_m));
  double total = 0.0, seen = 0.0;
  std::array<double, 6> side_total{}, side_seen{};
  for (const auto& t : mesh_O.triangles) {
    const Eigen::Vector3d a = mesh_O.vertices[t[0]], b = mesh_O.vertices[t[1]], c = mesh_O.vertices[t[2]];
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    const double area = 0.5 * cross.norm();
    if (!(area > 0.0)) continue;
    const Eigen::Vector3d n = cross.normalized();
    const bool is_seen =
        grid.Nearest(((a + b + c) / 3.0).cast<float>(), static_cast<float>(seen_distance_m)) >= 0;
    total += area;
    seen += is_seen ? area : 0.0;
    for (int side = 0; side < 6; ++side) {
      if (n.dot(SideAxis(side)) < std::cos(M_PI / 4.0)) continue;
      side_total[side] += area;
      side_seen[side] += is_seen ? area : 0.0;
    }
  }
  out.seen_share = total > 0.0 ? seen / total : 0.0;
  // Every direction faces some of a closed part's surface: a side with (almost) no surface facing it was never
  // reconstructed, i.e. never seen.
  for (int side = 0; side < 6; ++side) {
    const bool no_surface = side_total[side] < 0.02 * total;
    out.side_seen_share[side] = no_surface ? 0.0 : side_seen[side] / side_total[side];
    if (out.side_seen_share[side] >= 0.5) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, no_surface ? "%s (no surface faces it)" : "%s (%.0f %% seen)", kSideNames[side],
                  100.0 * out.side_seen_share[side]);
    out.unseen_sides.push_back(buf);
  }
  return out;
}

EstimatedSymmetry EstimateSymmetry(const PointCloud& cloud_O, double distance_m, double symmetric_share) {
  EstimatedSymmetry out;
  out.description = "none";
  if (cloud_O.size() < 10) return out;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : cloud_O.points) centre += p.cast<double>();
  centre /= static_cast<double>(cloud_O.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3f& p : cloud_O.points) cov += (p.cast<double>() - centre) * (p.cast<double>() - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(cov);
  const PointGrid grid(&cloud_O.points, static_cast<float>(distance_m));
  int best_rank = 0;  // 0 none, N for N-fold, 1000 continuous
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = eigen.eigenvectors().col(k).normalized();
    const int order = OrderAbout(cloud_O, grid, centre, axis, distance_m, symmetric_share);
    const int rank = order == 0 ? 1000 : (order == 1 ? 0 : order);
    if (rank <= best_rank) continue;
    best_rank = rank;
    out.symmetry.kind = order == 0 ? PartSymmetry::Kind::kContinuous : PartSymmetry::Kind::kDiscrete;
    out.symmetry.order = order == 0 ? 1 : order;
    out.symmetry.axis_O = axis;
    out.symmetry.point_O = centre;
    out.description = (order == 0 ? std::string("continuous") : std::to_string(order) + "-fold") + " about " +
                      AxisText(axis) + " through the seen points' centroid";
  }
  return out;
}

}  // namespace binpick
