#include "engine/recognition3d/icp_refine.h"

#include <cmath>

#include <Eigen/Cholesky>

namespace binpick {

IcpResult RefinePointToPlane(const PartModel& model, const Eigen::Isometry3d& X_SO_init, const PointCloud& scene_S,
                             const PointGrid& grid_S, const Eigen::Vector3f& viewpoint_S, const IcpParams& params) {
  IcpResult result;
  result.X_SO = X_SO_init;
  const auto& points_O = model.refine_points_O();
  const auto& normals_O = model.refine_normals_O();
  const double D = model.diameter_m();
  Eigen::Isometry3d X_SO = X_SO_init;
  bool any_ok = false;
  for (const double rel : params.max_distance_rel) {
    const float max_dist = static_cast<float>(rel * D);
    for (int it = 0; it < params.iterations_per_level; ++it) {
      const Eigen::Isometry3f X = X_SO.cast<float>();
      const Eigen::Vector3f toward_sensor_O =
          (X.inverse() * viewpoint_S - model.centre_O()).normalized();
      const int view = model.NearestView(toward_sensor_O);
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
      int count = 0;
      double sum_r2 = 0.0;
      for (size_t k = 0; k < points_O.size(); ++k) {
        if (!model.RefinePointVisible(view, static_cast<int>(k))) continue;
        const Eigen::Vector3f p = X * points_O[k];
        const Eigen::Vector3f n_m = X.linear() * normals_O[k];
        const int32_t j = grid_S.Nearest(p, max_dist);
        if (j < 0) continue;
        const Eigen::Vector3f& n = scene_S.normals[j];
        if (n.dot(n_m) < params.min_normal_dot) continue;
        const double r = (p - scene_S.points[j]).dot(n);
        // Huber-like weight: full weight within a third of the level distance.
        const double h = max_dist / 3.0;
        const double w = std::abs(r) <= h ? 1.0 : h / std::abs(r);
        const Eigen::Vector3d pd = p.cast<double>(), nd = n.cast<double>();
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = pd.cross(nd);
        J.tail<3>() = nd;
        A.noalias() += w * J * J.transpose();
        b.noalias() -= w * r * J;
        if (params.point_to_point_weight > 0.0) {
          // e(dX) = e + omega x p + t: constrains the motions a flat face leaves free (its outline does).
          const Eigen::Vector3d e = pd - scene_S.points[j].cast<double>();
          Eigen::Matrix<double, 3, 6> Jp;
          Jp.leftCols<3>() << 0.0, pd.z(), -pd.y(), -pd.z(), 0.0, pd.x(), pd.y(), -pd.x(), 0.0;
          Jp.rightCols<3>().setIdentity();
          const double wp = w * params.point_to_point_weight;
          A.noalias() += wp * Jp.transpose() * Jp;
          b.noalias() -= wp * Jp.transpose() * e;
        }
        sum_r2 += r * r;
        ++count;
      }
      result.iterations++;
      if (count < params.min_correspondences) break;
      any_ok = true;
      result.correspondences = count;
      result.rms_m = std::sqrt(sum_r2 / count);
      const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
      if (!x.allFinite()) break;
      const Eigen::Vector3d omega = x.head<3>();
      Eigen::Isometry3d dX = Eigen::Isometry3d::Identity();
      if (omega.norm() > 1e-12) dX.linear() = Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix();
      dX.translation() = x.tail<3>();
      X_SO = dX * X_SO;
      // Re-orthonormalise (accumulated float/double drift).
      X_SO.linear() = Eigen::Quaterniond(X_SO.linear()).normalized().toRotationMatrix();
      if (x.tail<3>().norm() + omega.norm() * 0.5 * D < params.convergence_m) break;
    }
  }
  result.ok = any_ok;
  if (any_ok) result.X_SO = X_SO;
  return result;
}

}  // namespace binpick
