#include "engine/calibration/pattern_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <unordered_map>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "absl/strings/str_cat.h"
#include "engine/calibration/rigid_point_fit.h"
#include "engine/geometry/rigid_transform.h"

namespace binpick {
namespace {

std::string Mm(double metres) { return absl::StrCat(std::round(metres * 1e5) / 100.0, " mm"); }

absl::Status CheckPose(const Eigen::Isometry3d& X, const char* name) {
  if (!X.matrix().allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(name, " is not finite (NaN or Inf)"));
  }
  if (!IsRotation(X.linear(), 1e-6)) {
    return absl::InvalidArgumentError(absl::StrCat(name, "'s rotation is not orthonormal with determinant +1"));
  }
  return absl::OkStatus();
}

std::vector<Eigen::Vector3d> FinitePoints(const std::vector<Eigen::Vector3d>& cloud) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(cloud.size());
  for (const auto& p : cloud) {
    if (p.allFinite()) out.push_back(p);
  }
  return out;
}

// Sum of (w *) squared radial residuals for centre c.
double SphereCost(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& c, double r, double huber) {
  double cost = 0.0;
  for (const auto& p : pts) {
    const double e = std::abs((p - c).norm() - r);
    cost += e <= huber ? 0.5 * e * e : huber * (e - 0.5 * huber);
  }
  return cost;
}

// Gauss-Newton on the radial residual |p - c| - r. huber > 0: IRLS Huber weights; mask (non-empty) restricts to
// points with mask[i]. Returns iterations run; c is updated in place.
int GaussNewtonSphere(const std::vector<Eigen::Vector3d>& pts, double r, double huber, const std::vector<bool>& mask,
                      int max_iterations, Eigen::Vector3d* c) {
  int it = 0;
  for (; it < max_iterations; ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jte = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < pts.size(); ++i) {
      if (!mask.empty() && !mask[i]) continue;
      const Eigen::Vector3d d = pts[i] - *c;
      const double dist = d.norm();
      if (dist < 1e-12) continue;
      const double e = dist - r;
      const double w = (huber > 0.0 && std::abs(e) > huber) ? huber / std::abs(e) : 1.0;
      const Eigen::Vector3d J = -d / dist;  // d e / d c
      JtJ += w * J * J.transpose();
      Jte += w * J * e;
    }
    const Eigen::Vector3d step = -JtJ.ldlt().solve(Jte);
    if (!step.allFinite()) return -1;
    *c += step;
    if (step.norm() < 1e-9) {
      ++it;
      break;
    }
  }
  return it;
}

// Algebraic sphere fit (free radius): |p|^2 = 2 c.p + k. Returns false if degenerate.
bool AlgebraicSphere(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d* c, double* radius) {
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  Eigen::Vector4d Atb = Eigen::Vector4d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  for (const auto& p0 : pts) {  // centred for conditioning
    const Eigen::Vector3d p = p0 - mean;
    const Eigen::Vector4d a(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0);
    AtA += a * a.transpose();
    Atb += a * p.squaredNorm();
  }
  const Eigen::Vector4d x = AtA.ldlt().solve(Atb);
  if (!x.allFinite()) return false;
  *c = x.head<3>() + mean;
  const double r2 = x(3) + x.head<3>().squaredNorm();
  if (!(r2 > 0.0)) return false;
  *radius = std::sqrt(r2);
  return true;
}

// Voxel key for Euclidean clustering.
struct VoxelKey {
  int64_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct VoxelKeyHash {
  size_t operator()(const VoxelKey& k) const {
    return static_cast<size_t>(k.x * 73856093LL) ^ static_cast<size_t>(k.y * 19349663LL) ^
           static_cast<size_t>(k.z * 83492791LL);
  }
};

// Euclidean clusters (indices into pts), each in ascending index order, clusters ordered by first index.
std::vector<std::vector<int>> EuclideanClusters(const std::vector<Eigen::Vector3d>& pts, double tol) {
  std::unordered_map<VoxelKey, std::vector<int>, VoxelKeyHash> grid;
  auto key_of = [tol](const Eigen::Vector3d& p) {
    return VoxelKey{static_cast<int64_t>(std::floor(p.x() / tol)), static_cast<int64_t>(std::floor(p.y() / tol)),
                    static_cast<int64_t>(std::floor(p.z() / tol))};
  };
  for (int i = 0; i < static_cast<int>(pts.size()); ++i) grid[key_of(pts[i])].push_back(i);
  std::vector<int> label(pts.size(), -1);
  std::vector<std::vector<int>> clusters;
  const double tol2 = tol * tol;
  for (int seed = 0; seed < static_cast<int>(pts.size()); ++seed) {
    if (label[seed] >= 0) continue;
    const int id = static_cast<int>(clusters.size());
    std::vector<int> members{seed};
    label[seed] = id;
    for (size_t head = 0; head < members.size(); ++head) {
      const Eigen::Vector3d& p = pts[members[head]];
      const VoxelKey k = key_of(p);
      for (int64_t dx = -1; dx <= 1; ++dx)
        for (int64_t dy = -1; dy <= 1; ++dy)
          for (int64_t dz = -1; dz <= 1; ++dz) {
            auto cell = grid.find(VoxelKey{k.x + dx, k.y + dy, k.z + dz});
            if (cell == grid.end()) continue;
            for (int j : cell->second) {
              if (label[j] < 0 && (pts[j] - p).squaredNorm() <= tol2) {
                label[j] = id;
                members.push_back(j);
              }
            }
          }
    }
    std::sort(members.begin(), members.end());
    clusters.push_back(std::move(members));
  }
  return clusters;
}

}  // namespace

absl::StatusOr<Eigen::Isometry3d> SensorToWorldFromPattern(const Eigen::Isometry3d& X_WP,
                                                           const Eigen::Isometry3d& X_SP) {
  if (absl::Status s = CheckPose(X_WP, "X_WP (pattern taught as robot user frame)"); !s.ok()) return s;
  if (absl::Status s = CheckPose(X_SP, "X_SP (pattern measured by the sensor)"); !s.ok()) return s;
  Eigen::Isometry3d X_WS = X_WP * X_SP.inverse();
  // Re-orthonormalise the product's rotation against round-off.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(X_WS.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  X_WS.linear() = svd.matrixU() * svd.matrixV().transpose();
  return X_WS;
}

SpherePattern DefaultSpherePattern() {
  SpherePattern pattern;
  pattern.sphere_radius_m = 0.020;
  const double kMm = 1e-3;
  pattern.p_PC = {{0 * kMm, 0 * kMm, 0},     {540 * kMm, 0 * kMm, 0},  {0 * kMm, 340 * kMm, 0},
                  {140 * kMm, 80 * kMm, 0}, {250 * kMm, 340 * kMm, 0}, {370 * kMm, 310 * kMm, 0}};
  return pattern;
}

absl::Status ValidateSpherePattern(const SpherePattern& pattern, double distance_tolerance_m) {
  const int n = static_cast<int>(pattern.p_PC.size());
  if (!(pattern.sphere_radius_m > 0.0) || !std::isfinite(pattern.sphere_radius_m)) {
    return absl::InvalidArgumentError("sphere pattern: the sphere radius must be a finite value > 0 (metres)");
  }
  if (n < 4) {
    return absl::InvalidArgumentError(
        absl::StrCat("sphere pattern: needs at least 4 spheres (3 fix the pose, more verify it), has ", n));
  }
  for (int i = 0; i < n; ++i) {
    if (!pattern.p_PC[i].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("sphere pattern: centre ", i, " is not finite"));
    }
  }
  std::vector<double> distances;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double d = (pattern.p_PC[i] - pattern.p_PC[j]).norm();
      if (d <= 2 * pattern.sphere_radius_m + 0.010) {
        return absl::InvalidArgumentError(absl::StrCat("sphere pattern: spheres ", i, " and ", j, " are only ",
                                                       Mm(d), " apart; keep at least 2 radii + 10 mm"));
      }
      distances.push_back(d);
      for (int k = j + 1; k < n; ++k) {
        if (CollinearityRatio({pattern.p_PC[i], pattern.p_PC[j], pattern.p_PC[k]}) < 0.05) {
          return absl::InvalidArgumentError(
              absl::StrCat("sphere pattern: centres ", i, ", ", j, ", ", k, " are (nearly) collinear"));
        }
      }
    }
  }
  std::sort(distances.begin(), distances.end());
  for (size_t i = 1; i < distances.size(); ++i) {
    if (distances[i] - distances[i - 1] <= 2 * distance_tolerance_m) {
      return absl::InvalidArgumentError(absl::StrCat(
          "sphere pattern: two centre distances (", Mm(distances[i - 1]), ", ", Mm(distances[i]),
          ") differ by less than 2 x the matching tolerance; the layout is ambiguous, make it more asymmetric"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<SphereFit> FitSphereKnownRadius(const std::vector<Eigen::Vector3d>& points_S, double radius_m,
                                               const SphereFitParams& params, const Eigen::Vector3d* initial_p_SC) {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) {
    return absl::InvalidArgumentError("sphere fit: radius must be a finite value > 0 (metres)");
  }
  if (static_cast<int>(points_S.size()) < std::max(4, params.min_points)) {
    return absl::InvalidArgumentError(absl::StrCat("sphere fit: ", points_S.size(), " points, need at least ",
                                                   std::max(4, params.min_points)));
  }
  for (size_t i = 0; i < points_S.size(); ++i) {
    if (!points_S[i].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("sphere fit: point ", i, " is not finite"));
    }
  }
  // Initial centres. The visible cap faces the sensor (at the origin of S), so the centre is behind it.
  std::vector<Eigen::Vector3d> starts;
  if (initial_p_SC != nullptr) {
    starts.push_back(*initial_p_SC);
  } else {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& p : points_S) centroid += p;
    centroid /= static_cast<double>(points_S.size());
    const Eigen::Vector3d away = centroid.norm() > 1e-9 ? centroid.normalized() : Eigen::Vector3d::UnitZ();
    starts.push_back(centroid + 0.5 * radius_m * away);
    Eigen::Vector3d c_alg;
    double r_alg = 0.0;
    if (AlgebraicSphere(points_S, &c_alg, &r_alg) && r_alg > 0.5 * radius_m && r_alg < 2.0 * radius_m) {
      starts.push_back(c_alg);
    }
  }
  SphereFit best;
  double best_cost = std::numeric_limits<double>::infinity();
  bool any = false;
  for (const Eigen::Vector3d& start : starts) {
    Eigen::Vector3d c = start;
    const int it = GaussNewtonSphere(points_S, radius_m, params.huber_m, {}, params.max_iterations, &c);
    if (it < 0 || !c.allFinite()) continue;
    const double cost = SphereCost(points_S, c, radius_m, params.huber_m);
    if (cost < best_cost) {
      best_cost = cost;
      best.p_SC = c;
      best.iterations = it;
      any = true;
    }
  }
  if (!any) return absl::InvalidArgumentError("sphere fit did not converge; check the radius and the points");
  // Final stage: plain least squares on the inliers.
  std::vector<bool> inliers(points_S.size());
  for (int round = 0; round < 3; ++round) {
    int count = 0;
    for (size_t i = 0; i < points_S.size(); ++i) {
      inliers[i] = std::abs((points_S[i] - best.p_SC).norm() - radius_m) <= params.inlier_threshold_m;
      count += inliers[i];
    }
    if (count < 4) {
      return absl::InvalidArgumentError(absl::StrCat("sphere fit: only ", count, " of ", points_S.size(),
                                                     " points lie on a sphere of radius ", Mm(radius_m)));
    }
    const int it = GaussNewtonSphere(points_S, radius_m, 0.0, inliers, params.max_iterations, &best.p_SC);
    if (it < 0 || !best.p_SC.allFinite()) {
      return absl::InvalidArgumentError("sphere fit did not converge on its inliers");
    }
    best.iterations += it;
  }
  best.num_points = static_cast<int>(points_S.size());
  best.num_inliers = 0;
  double sum2 = 0.0;
  for (const Eigen::Vector3d& p_S : points_S) {
    const double e = (p_S - best.p_SC).norm() - radius_m;
    if (std::abs(e) <= params.inlier_threshold_m) {
      ++best.num_inliers;
      sum2 += e * e;
    }
  }
  best.rms_m = best.num_inliers > 0 ? std::sqrt(sum2 / best.num_inliers) : 0.0;
  return best;
}

absl::StatusOr<std::vector<SphereFit>> FindSpheresInRegions(const std::vector<Eigen::Vector3d>& cloud_S,
                                                            const std::vector<Eigen::Vector3d>& approx_p_SC,
                                                            double radius_m, const SphereSearchParams& params) {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) {
    return absl::InvalidArgumentError("sphere search: radius must be a finite value > 0 (metres)");
  }
  const std::vector<Eigen::Vector3d> cloud = FinitePoints(cloud_S);
  const double region = params.region_radius_rel * radius_m;
  std::vector<SphereFit> fits;
  for (size_t k = 0; k < approx_p_SC.size(); ++k) {
    if (!approx_p_SC[k].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("sphere search: approximate centre ", k, " is not finite"));
    }
    std::vector<Eigen::Vector3d> pts;
    for (const auto& p : cloud) {
      if ((p - approx_p_SC[k]).squaredNorm() <= region * region) pts.push_back(p);
    }
    absl::StatusOr<SphereFit> fit = FitSphereKnownRadius(pts, radius_m, params.fit, &approx_p_SC[k]);
    if (!fit.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("no sphere found near approximate centre ", k, " (",
                                                     pts.size(), " points within ", Mm(region), "): ",
                                                     fit.status().message()));
    }
    fits.push_back(*fit);
  }
  return fits;
}

absl::StatusOr<std::vector<SphereFit>> FindSpheresByClustering(const std::vector<Eigen::Vector3d>& cloud_S,
                                                               double radius_m, const SphereSearchParams& params) {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) {
    return absl::InvalidArgumentError("sphere search: radius must be a finite value > 0 (metres)");
  }
  if (!(params.cluster_tolerance_m > 0.0)) {
    return absl::InvalidArgumentError("sphere search: cluster tolerance must be > 0 (metres)");
  }
  std::vector<Eigen::Vector3d> pts = FinitePoints(cloud_S);
  if (params.remove_dominant_plane && pts.size() >= 3) {
    // Plane RANSAC (seeded) for the plate; keep what stands out of it towards the sensor.
    std::mt19937 rng(params.seed);
    std::uniform_int_distribution<size_t> pick(0, pts.size() - 1);
    Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
    double best_d = 0.0;
    size_t best_count = 0;
    for (int it = 0; it < params.plane_iterations; ++it) {
      const Eigen::Vector3d& a = pts[pick(rng)];
      const Eigen::Vector3d& b = pts[pick(rng)];
      const Eigen::Vector3d& c = pts[pick(rng)];
      Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-12) continue;
      n.normalize();
      const double d = -n.dot(a);
      size_t count = 0;
      for (size_t i = 0; i < pts.size(); i += 7) {  // score on a subsample; refit below uses all points
        if (std::abs(n.dot(pts[i]) + d) <= params.plane_threshold_m) ++count;
      }
      if (count > best_count) {
        best_count = count;
        best_n = n;
        best_d = d;
      }
    }
    if (best_count > 0) {
      // Least-squares refit on the inliers, then orient the normal towards the sensor (origin of S).
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      std::vector<Eigen::Vector3d> in;
      for (const auto& p : pts) {
        if (std::abs(best_n.dot(p) + best_d) <= params.plane_threshold_m) in.push_back(p);
      }
      for (const auto& p : in) mean += p;
      mean /= static_cast<double>(in.size());
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      for (const auto& p : in) scatter += (p - mean) * (p - mean).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
      Eigen::Vector3d n = eig.eigenvectors().col(0);
      if (n.dot(-mean) < 0.0) n = -n;  // towards the sensor
      std::vector<Eigen::Vector3d> kept;
      for (const auto& p : pts) {
        if (n.dot(p - mean) > params.plate_clearance_m) kept.push_back(p);
      }
      pts = std::move(kept);
    }
  }
  std::vector<SphereFit> spheres;
  for (const std::vector<int>& cluster : EuclideanClusters(pts, params.cluster_tolerance_m)) {
    if (static_cast<int>(cluster.size()) < params.fit.min_points) continue;
    std::vector<Eigen::Vector3d> cpts;
    cpts.reserve(cluster.size());
    Eigen::Vector3d lo = pts[cluster[0]], hi = pts[cluster[0]];
    for (int i : cluster) {
      cpts.push_back(pts[i]);
      lo = lo.cwiseMin(pts[i]);
      hi = hi.cwiseMax(pts[i]);
    }
    if ((hi - lo).norm() > 2.0 * std::sqrt(3.0) * radius_m + 2 * params.cluster_tolerance_m) continue;  // too big
    absl::StatusOr<SphereFit> fit = FitSphereKnownRadius(cpts, radius_m, params.fit);
    if (!fit.ok()) continue;
    if (fit->rms_m > params.max_rms_m) continue;
    if (fit->num_inliers < params.min_inlier_fraction * fit->num_points) continue;
    spheres.push_back(*fit);
  }
  return spheres;
}

namespace {

// Assigns every found centre to the nearest unused pattern sphere within tol under X_SP (greedy by distance, ties
// by found then pattern index): (*index)[a] = pattern sphere of found centre a, or -1. Returns the number
// assigned; *sum2 = the sum of their squared distances.
int AssignToPattern(const Eigen::Isometry3d& X_SP, const std::vector<Eigen::Vector3d>& found_p_SC,
                    const SpherePattern& pattern, double tol, std::vector<int>* index, double* sum2) {
  const int m = static_cast<int>(found_p_SC.size());
  const int n = static_cast<int>(pattern.p_PC.size());
  struct Cand {
    double d;
    int a, i;
  };
  std::vector<Cand> cands;
  for (int a = 0; a < m; ++a)
    for (int i = 0; i < n; ++i) {
      const double d = (X_SP * pattern.p_PC[i] - found_p_SC[a]).norm();
      if (d <= tol) cands.push_back({d, a, i});
    }
  std::sort(cands.begin(), cands.end(), [](const Cand& x, const Cand& y) {
    return x.d != y.d ? x.d < y.d : (x.a != y.a ? x.a < y.a : x.i < y.i);
  });
  index->assign(m, -1);
  std::vector<bool> used(n, false);
  int count = 0;
  *sum2 = 0.0;
  for (const Cand& c : cands) {
    if ((*index)[c.a] >= 0 || used[c.i]) continue;
    (*index)[c.a] = c.i;
    used[c.i] = true;
    ++count;
    *sum2 += c.d * c.d;
  }
  return count;
}

// Every triple of found centres against every triple of pattern spheres with the same pairwise distances (within
// tol): the pose X_SP of the triple, then the assignment of all centres under it. Keeps the assignment with the
// most matches (ties: the smaller sum of squares); returns its count and *best_index.
int BestTripleAssignment(const std::vector<Eigen::Vector3d>& found_p_SC, const SpherePattern& pattern, double tol,
                         std::vector<int>* best_index) {
  const int m = static_cast<int>(found_p_SC.size());
  const int n = static_cast<int>(pattern.p_PC.size());
  auto dS = [&](int a, int b) { return (found_p_SC[a] - found_p_SC[b]).norm(); };
  auto dP = [&](int i, int j) { return (pattern.p_PC[i] - pattern.p_PC[j]).norm(); };
  int best_count = 0;
  double best_sum2 = 0.0;
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b)
      for (int c = b + 1; c < m; ++c) {
        const double dab = dS(a, b), dbc = dS(b, c), dac = dS(a, c);
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            if (j == i || std::abs(dab - dP(i, j)) > tol) continue;
            for (int k = 0; k < n; ++k) {
              if (k == i || k == j || std::abs(dbc - dP(j, k)) > tol || std::abs(dac - dP(i, k)) > tol) continue;
              const Eigen::Isometry3d X_SP =
                  KabschRigidFit({pattern.p_PC[i], pattern.p_PC[j], pattern.p_PC[k]},
                                 {found_p_SC[a], found_p_SC[b], found_p_SC[c]});
              std::vector<int> index;
              double sum2 = 0.0;
              const int count = AssignToPattern(X_SP, found_p_SC, pattern, tol, &index, &sum2);
              if (count > best_count || (count == best_count && sum2 < best_sum2)) {
                best_count = count;
                best_sum2 = sum2;
                *best_index = std::move(index);
              }
            }
          }
      }
  return best_count;
}

// Least squares over all matched spheres of `index`, with up to two re-assignment rounds under the refined pose;
// the residual of every matched pattern sphere.
PatternMeasurement RefinePatternMatch(const std::vector<Eigen::Vector3d>& found_p_SC, const SpherePattern& pattern,
                                      double tol, int need, std::vector<int> index) {
  const int m = static_cast<int>(found_p_SC.size());
  PatternMeasurement out;
  for (int round = 0; round < 3; ++round) {
    std::vector<Eigen::Vector3d> p_P, p_S;
    for (int a = 0; a < m; ++a) {
      if (index[a] >= 0) {
        p_P.push_back(pattern.p_PC[index[a]]);
        p_S.push_back(found_p_SC[a]);
      }
    }
    out.X_SP = KabschRigidFit(p_P, p_S);
    double sum2 = 0.0;
    std::vector<int> next;
    const int count = AssignToPattern(out.X_SP, found_p_SC, pattern, tol, &next, &sum2);
    if (count < need || next == index || round == 2) break;  // X_SP matches `index`
    index = std::move(next);
  }
  out.pattern_index = index;
  out.residuals_m.assign(pattern.p_PC.size(), -1.0);
  double sum2 = 0.0;
  for (int a = 0; a < m; ++a) {
    if (index[a] < 0) continue;
    const double r = (out.X_SP * pattern.p_PC[index[a]] - found_p_SC[a]).norm();
    out.residuals_m[index[a]] = r;
    sum2 += r * r;
    ++out.num_matched;
  }
  out.rms_m = std::sqrt(sum2 / out.num_matched);
  return out;
}

}  // namespace

absl::StatusOr<PatternMeasurement> MatchSpherePattern(const std::vector<Eigen::Vector3d>& found_p_SC,
                                                      const SpherePattern& pattern, const PatternMatchParams& params) {
  if (absl::Status s = ValidateSpherePattern(pattern, params.distance_tolerance_m); !s.ok()) return s;
  const int m = static_cast<int>(found_p_SC.size());
  const int need = std::max(3, params.min_matched);
  for (int a = 0; a < m; ++a) {
    if (!found_p_SC[a].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("found sphere centre ", a, " is not finite"));
    }
  }
  if (m < need) {
    return absl::InvalidArgumentError(absl::StrCat("pattern not found: ", m, " spheres found, need at least ",
                                                   need, "; check the pattern is in view and the sphere radius"));
  }
  const double tol = params.distance_tolerance_m;
  std::vector<int> best_index;
  const int best_count = BestTripleAssignment(found_p_SC, pattern, tol, &best_index);
  if (best_count < need) {
    return absl::InvalidArgumentError(absl::StrCat(
        "pattern not found: at most ", best_count, " of ", m, " found spheres fit the pattern layout within ",
        Mm(tol), ", need ", need, "; check the pattern is fully in view, the layout and the sphere radius"));
  }
  return RefinePatternMatch(found_p_SC, pattern, tol, need, std::move(best_index));
}

absl::StatusOr<PatternMeasurement> MeasureSpherePatternInCloud(const std::vector<Eigen::Vector3d>& cloud_S,
                                                               const SpherePattern& pattern,
                                                               const SphereSearchParams& search,
                                                               const PatternMatchParams& match) {
  if (absl::Status s = ValidateSpherePattern(pattern, match.distance_tolerance_m); !s.ok()) return s;
  absl::StatusOr<std::vector<SphereFit>> spheres = FindSpheresByClustering(cloud_S, pattern.sphere_radius_m, search);
  if (!spheres.ok()) return spheres.status();
  std::vector<Eigen::Vector3d> centres;
  for (const SphereFit& s : *spheres) centres.push_back(s.p_SC);
  absl::StatusOr<PatternMeasurement> measurement = MatchSpherePattern(centres, pattern, match);
  if (!measurement.ok()) return measurement.status();
  measurement->spheres = std::move(*spheres);
  return measurement;
}

}  // namespace binpick
