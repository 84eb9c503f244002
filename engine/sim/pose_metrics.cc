#include "engine/sim/pose_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include <Eigen/Eigenvalues>

namespace binpick {
namespace {

// Width of the points along unit direction d.
double WidthAlong(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& d) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : points) {
    lo = std::min(lo, p.dot(d));
    hi = std::max(hi, p.dot(d));
  }
  return hi - lo;
}

// The principal directions of the samples whose width is within 2 % of the least.
std::vector<Eigen::Vector3d> ThinAxes(const std::vector<Eigen::Vector3d>& samples_O, const Eigen::Vector3d& c_O) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : samples_O) cov += (p - c_O) * (p - c_O).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(cov);
  double widths[3], least = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) least = std::min(least, widths[k] = WidthAlong(samples_O, pca.eigenvectors().col(k)));
  std::vector<Eigen::Vector3d> thin;
  for (int k = 0; k < 3; ++k) {
    if (widths[k] <= 1.02 * least) thin.push_back(pca.eigenvectors().col(k));
  }
  return thin;
}

}  // namespace

SymmetricPoseMetric::SymmetricPoseMetric(const TriangleMesh& mesh_O, PartSymmetries symmetries, int points)
    : points_O_(SampleOuterSurface(mesh_O, points)), symmetries_(std::move(symmetries)) {
  for (const auto& p : points_O_) points_centroid_O_ += p;
  if (!points_O_.empty()) points_centroid_O_ /= static_cast<double>(points_O_.size());
  thin_axes_O_ = ThinAxes(SampleOuterSurface(mesh_O, 20000), symmetries_.centroid_O);
}

double SymmetricPoseMetric::Add(const Eigen::Isometry3d& X_WO_est, const Eigen::Isometry3d& X_WO_true,
                                double stop_above_m) const {
  if (points_O_.empty()) return 0.0;
  // Mean displacement >= the displacement of the mean: |X_est c' - X_true e c'| >= |X_est c' - X_true c| - |c' - c|
  // for the samples' centroid c' and the area centroid c that every element e fixes.
  // (1 mm spare: the elements' axes, fitted to samples, pass the area centroid within a fraction of that).
  const double bound = (X_WO_est * points_centroid_O_ - X_WO_true * symmetries_.centroid_O).norm() -
                       (points_centroid_O_ - symmetries_.centroid_O).norm() - 1e-3;
  if (bound > stop_above_m) return bound;
  double best_sum = std::numeric_limits<double>::infinity();
  size_t best = 0;
  for (size_t k = 0; k < symmetries_.elements.size(); ++k) {
    const double sum = SumOfDistances(X_WO_est, X_WO_true * symmetries_.elements[k], best_sum);
    if (sum < best_sum) best_sum = sum, best = k;
  }
  if (symmetries_.continuous_axis_O) {
    // The sampled continuous turns are 1 deg apart: the best one turned on by up to half a step, 0.05 deg at a time.
    const double step = 2.0 * M_PI / 360.0;
    for (int i = -10; i <= 10; ++i) {
      Eigen::Isometry3d X_OO = Eigen::Isometry3d::Identity();
      X_OO.translate(symmetries_.continuous_point_O);
      X_OO.rotate(Eigen::AngleAxisd(0.05 * i * step, *symmetries_.continuous_axis_O));
      X_OO.translate(-symmetries_.continuous_point_O);
      best_sum = std::min(best_sum, SumOfDistances(X_WO_est, X_WO_true * symmetries_.elements[best] * X_OO, best_sum));
    }
  }
  return best_sum / static_cast<double>(points_O_.size());
}

double SymmetricPoseMetric::SumOfDistances(const Eigen::Isometry3d& X_WO_a, const Eigen::Isometry3d& X_WO_b,
                                           double stop_above) const {
  double sum = 0.0;
  for (const auto& p : points_O_) {
    sum += (X_WO_a * p - X_WO_b * p).norm();
    if (sum >= stop_above) break;
  }
  return sum;
}

PoseError SymmetricPoseMetric::Error(const Eigen::Isometry3d& X_WO_est, const Eigen::Isometry3d& X_WO_true) const {
  PoseError e;
  e.add_m = Add(X_WO_est, X_WO_true);
  e.translation_m = (X_WO_est * symmetries_.centroid_O - X_WO_true * symmetries_.centroid_O).norm();
  e.rotation_rad = std::numeric_limits<double>::infinity();
  for (const Eigen::Isometry3d& X_OO : symmetries_.elements) {
    if (symmetries_.continuous_axis_O) {
      // Round about the axis: the error is the angle between the axis directions (exact, not the 1 deg samples).
      const Eigen::Vector3d& a_O = *symmetries_.continuous_axis_O;
      const double c = (X_WO_est.linear() * a_O).dot(X_WO_true.linear() * X_OO.linear() * a_O);
      e.rotation_rad = std::min(e.rotation_rad, std::acos(std::clamp(c, -1.0, 1.0)));
      continue;
    }
    const Eigen::Matrix3d R = X_WO_est.linear().transpose() * X_WO_true.linear() * X_OO.linear();
    e.rotation_rad = std::min(e.rotation_rad, Eigen::AngleAxisd(R).angle());
  }
  return e;
}

bool SymmetricPoseMetric::LiesFlat(const Eigen::Isometry3d& X_WO, double max_tilt_rad) const {
  const Eigen::Vector3d up_O = X_WO.linear().transpose() * Eigen::Vector3d::UnitZ();
  double in_span2 = 0.0;  // squared length of up_O's projection onto the thin axes' span (orthonormal axes)
  for (const auto& a : thin_axes_O_) in_span2 += std::pow(up_O.dot(a), 2);
  return std::sqrt(in_span2) >= std::cos(max_tilt_rad);
}

OneToOneMatch MatchOneToOne(const std::vector<std::vector<double>>& score, int num_instances, double threshold) {
  OneToOneMatch m;
  m.instance_of_detection.assign(score.size(), -1);
  m.detection_of_instance.assign(num_instances, -1);
  std::vector<std::tuple<double, int, int>> pairs;
  for (size_t d = 0; d < score.size(); ++d) {
    for (int i = 0; i < num_instances && i < static_cast<int>(score[d].size()); ++i) {
      if (score[d][i] < threshold) pairs.emplace_back(score[d][i], static_cast<int>(d), i);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  for (const auto& [s, d, i] : pairs) {
    if (m.instance_of_detection[d] >= 0 || m.detection_of_instance[i] >= 0) continue;
    m.instance_of_detection[d] = i;
    m.detection_of_instance[i] = d;
  }
  return m;
}

}  // namespace binpick
