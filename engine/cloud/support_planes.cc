#include "engine/cloud/support_planes.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Eigenvalues>

namespace binpick {
namespace {

using Plane = Eigen::Hyperplane<double, 3>;

// Every k-th finite point, k chosen so at most max_points remain (the same points for the same cloud).
pcl::PointCloud<pcl::PointXYZ>::Ptr StridedSample(const PointCloud& cloud, int max_points) {
  int64_t finite = 0;
  for (const Eigen::Vector3f& p : cloud.points) finite += p.allFinite() ? 1 : 0;
  const int64_t stride = std::max<int64_t>(1, (finite + max_points - 1) / std::max(1, max_points));
  auto sample = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  int64_t k = 0;
  for (const Eigen::Vector3f& p : cloud.points) {
    if (p.allFinite() && k++ % stride == 0) sample->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  return sample;
}

// The plane of RANSAC's coefficients (a, b, c, d), unit normal turned toward the sensor at the origin (d > 0).
Plane TowardSensor(const pcl::ModelCoefficients& c) {
  Eigen::Vector3d n(c.values[0], c.values[1], c.values[2]);
  double d = c.values[3];
  const double length = n.norm();
  n /= length;
  d /= length;
  return d >= 0.0 ? Plane(n, d) : Plane(-n, -d);
}

// Extents of the inliers along the plane's two in-plane principal axes (max - min of the projections).
struct Extents {
  double major = 0.0, minor = 0.0;
};

Extents InPlaneExtents(const pcl::PointCloud<pcl::PointXYZ>& sample, const std::vector<int>& inliers, const Plane& plane) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const int i : inliers) mean += sample[i].getVector3fMap().cast<double>();
  mean /= static_cast<double>(inliers.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const int i : inliers) {
    const Eigen::Vector3d q = plane.projection(sample[i].getVector3fMap().cast<double>()) - mean;
    covariance += q * q.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  Extents out;
  for (const int axis : {1, 2}) {  // col 0: the normal (no spread), 1: the minor axis, 2: the major axis
    const Eigen::Vector3d direction = eigen.eigenvectors().col(axis);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const int i : inliers) {
      const double s = direction.dot(sample[i].getVector3fMap().cast<double>() - mean);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
    (axis == 1 ? out.minor : out.major) = hi - lo;
  }
  return out;
}

// Share of the sample lying farther than `depth` behind the plane (away from the sensor).
double BehindFraction(const pcl::PointCloud<pcl::PointXYZ>& sample, const Plane& plane, double depth) {
  int64_t behind = 0;
  for (const pcl::PointXYZ& p : sample) behind += plane.signedDistance(p.getVector3fMap().cast<double>()) < -depth;
  return sample.empty() ? 0.0 : static_cast<double>(behind) / static_cast<double>(sample.size());
}

// The sample without the points at `inliers`.
pcl::PointCloud<pcl::PointXYZ>::Ptr Without(const pcl::PointCloud<pcl::PointXYZ>& sample, const std::vector<int>& inliers) {
  std::vector<int> sorted = inliers;
  std::sort(sorted.begin(), sorted.end());
  auto rest = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  size_t next = 0;
  for (size_t i = 0; i < sample.size(); ++i) {
    if (next < sorted.size() && static_cast<size_t>(sorted[next]) == i) {
      ++next;
      continue;
    }
    rest->push_back(sample[i]);
  }
  return rest;
}

}  // namespace

std::vector<Plane> EstimateSupportPlanes_S(const PointCloud& cloud_S, const SupportPlaneParams& params) {
  std::vector<Plane> planes;
  const pcl::PointCloud<pcl::PointXYZ>::Ptr all = StridedSample(cloud_S, params.max_sample_points);
  const double min_inliers = params.min_inlier_fraction * static_cast<double>(all->size());
  const double min_wall_inliers = std::max(3.0, params.min_wall_inlier_fraction * static_cast<double>(all->size()));
  if (all->size() < 3 || params.max_planes <= 0) return planes;
  pcl::SACSegmentation<pcl::PointXYZ> ransac;  // not random: PCL seeds its generator with a constant
  ransac.setModelType(pcl::SACMODEL_PLANE);
  ransac.setMethodType(pcl::SAC_RANSAC);
  ransac.setMaxIterations(params.max_iterations);
  ransac.setDistanceThreshold(params.distance_m);
  ransac.setOptimizeCoefficients(true);
  pcl::PointCloud<pcl::PointXYZ>::Ptr rest = all;
  // Up to max_planes refused planes besides the ones wanted: the largest plane may be a layer's tops, refused, with
  // the floor next; a bin seen without its cell has its walls' rims as one plane parallel to the floor (refused:
  // the floor lies behind it) and stray planes through parts before its smallest wall (with one try to spare, a
  // bin of 24 c-clamps lost its fourth wall, and the clamps matched it).
  for (int attempt = 0; attempt < 2 * params.max_planes && static_cast<int>(planes.size()) < params.max_planes;
       ++attempt) {
    if (static_cast<double>(rest->size()) < min_wall_inliers) break;
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    ransac.setInputCloud(rest);
    ransac.segment(inliers, coefficients);
    const double count = static_cast<double>(inliers.indices.size());
    if (count < min_wall_inliers || coefficients.values.size() != 4) break;
    const Plane plane = TowardSensor(coefficients);
    const Extents extents = InPlaneExtents(*rest, inliers.indices, plane);
    const bool in_front = BehindFraction(*all, plane, 3.0 * params.distance_m) <= params.max_behind_fraction;
    // The first support is the floor: large both ways. Later ones may be its walls: upright on it, longer than a
    // part, fewer points (seen at a grazing angle).
    const bool floor = planes.empty() && count >= min_inliers && extents.minor > params.min_extent_m;
    const bool wall = !planes.empty() && std::abs(plane.normal().dot(planes[0].normal())) < params.max_wall_cosine &&
                      extents.major > params.min_extent_m;
    if (in_front && (floor || wall)) planes.push_back(plane);
    rest = Without(*rest, inliers.indices);
  }
  return planes;
}

}  // namespace binpick
