#include "engine/recognition3d/part_symmetry.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <utility>

#include <Eigen/Eigenvalues>

#include "absl/strings/str_format.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {
namespace {

Eigen::Isometry3d TurnAbout(const Eigen::Vector3d& axis_O, const Eigen::Vector3d& centroid_O, double angle_rad) {
  return TurnAboutAxis(axis_O, centroid_O, angle_rad);
}

double RotationAngle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

// Principal axes (columns, ascending moments of the samples' covariance) and their eigenvalues.
Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> PrincipalAxes(const std::vector<Eigen::Vector3d>& samples_O,
                                                            const Eigen::Vector3d& centroid_O) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : samples_O) cov += (p - centroid_O) * (p - centroid_O).transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov / static_cast<double>(samples_O.size()));
}

// Candidate axes: the three principal axes first, then, within every plane of (near) equal moments, directions 1 deg
// apart.
std::vector<Eigen::Vector3d> CandidateAxes(const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>& pca) {
  const Eigen::Vector3d& lambda = pca.eigenvalues();
  const Eigen::Matrix3d& V = pca.eigenvectors();
  std::vector<Eigen::Vector3d> axes = {V.col(0), V.col(1), V.col(2)};
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (std::abs(lambda(i) - lambda(j)) > 0.02 * std::max(lambda(i), lambda(j))) continue;
    for (int deg = 1; deg < 180; ++deg) {
      const double a = deg * M_PI / 180.0;
      axes.push_back(std::cos(a) * V.col(i) + std::sin(a) * V.col(j));
    }
  }
  return axes;
}

// The samples as floats with a grid of cell `tolerance_m` over them (built once per part).
struct SampleIndex {
  SampleIndex(const std::vector<Eigen::Vector3d>& samples_O, double tolerance_m) {
    for (const auto& p : samples_O) points.push_back(p.cast<float>());
    grid = PointGrid(&points, static_cast<float>(tolerance_m));
  }
  SampleIndex(const SampleIndex&) = delete;
  std::vector<Eigen::Vector3f> points;
  PointGrid grid;
};

// Fraction of the samples X_OO moves farther than tolerance_m from all of them; the count stops above
// stop_above_fraction (then the fraction returned is just above it).
double OutlierFraction(const SampleIndex& index, const std::vector<Eigen::Vector3d>& samples_O,
                       const Eigen::Isometry3d& X_OO, double tolerance_m, double stop_above_fraction = 1.0) {
  const double stop = stop_above_fraction * static_cast<double>(samples_O.size());
  int64_t outliers = 0;
  for (const auto& p : samples_O) {
    if (index.grid.Nearest((X_OO * p).cast<float>(), static_cast<float>(tolerance_m)) < 0) ++outliers;
    if (outliers > stop) break;
  }
  return static_cast<double>(outliers) / static_cast<double>(std::max<size_t>(1, samples_O.size()));
}

// The axis of the turn X (a symmetry found on a coarse axis) made exact: a few rounds of nearest sample pairs and
// the least squares rigid fit (Kabsch), then the axis and its point nearest the centroid taken from the fit.
struct TurnAxis {
  Eigen::Vector3d axis_O, point_O;
};
TurnAxis RefineTurnAxis(const SampleIndex& index, const std::vector<Eigen::Vector3d>& samples_O,
                        const Eigen::Isometry3d& X, double tolerance_m, const Eigen::Vector3d& centroid_O) {
  const PointGrid& grid = index.grid;
  const std::vector<Eigen::Vector3f>& points = index.points;
  Eigen::Isometry3d X_fit = X;
  for (int round = 0; round < 40; ++round) {
    Eigen::Matrix3Xd from(3, samples_O.size()), to(3, samples_O.size());
    int n = 0;
    for (const auto& p : samples_O) {
      const Eigen::Vector3d q = X_fit * p;
      const int32_t k = grid.Nearest(q.cast<float>(), static_cast<float>(tolerance_m));
      if (k < 0) continue;
      from.col(n) = q, to.col(n) = points[k].cast<double>(), ++n;
    }
    if (n < 3) break;
    const Eigen::Matrix4d T = Eigen::umeyama(from.leftCols(n), to.leftCols(n), false);
    X_fit = Eigen::Isometry3d(T) * X_fit;
    const double moved_rad = Eigen::AngleAxisd(T.topLeftCorner<3, 3>()).angle();
    if (moved_rad < 1e-6 && T.topRightCorner<3, 1>().norm() < 1e-7) break;  // converged
  }
  const Eigen::AngleAxisd aa(X_fit.linear());
  Eigen::Vector3d axis = aa.axis();
  const Eigen::AngleAxisd coarse(X.linear());
  if (axis.dot(coarse.axis()) < 0) axis = -axis;
  // The point on the axis nearest the centroid: (I - R) p = t, least squares (R leaves the axis fixed).
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() - X_fit.linear();
  const Eigen::Vector3d dp =
      A.jacobiSvd(Eigen::ComputeFullU | Eigen::ComputeFullV).solve(X_fit.translation() - A * centroid_O);
  return {axis, centroid_O + dp};
}

// Adds X to `group` unless an element with the same rotation is there already; false when it was there.
bool AddElement(const Eigen::Isometry3d& X, std::vector<Eigen::Isometry3d>* group) {
  for (const auto& e : *group) {
    if (RotationAngleBetween(e, X) < 1e-3) return false;
  }
  group->push_back(X);
  return true;
}

// The group generated by `generators` (products until nothing new, at most max_elements).
std::vector<Eigen::Isometry3d> CloseGroup(const std::vector<Eigen::Isometry3d>& generators, size_t max_elements) {
  std::vector<Eigen::Isometry3d> group{Eigen::Isometry3d::Identity()};
  for (size_t k = 0; k < group.size() && group.size() < max_elements; ++k) {
    for (const auto& g : generators) {
      AddElement(group[k] * g, &group);
      if (group.size() >= max_elements) break;
    }
  }
  return group;
}

// The symmetry test of one mesh: its surface samples, their area centroid, the tolerance and the sample index.
struct SurfaceTest {
  static absl::StatusOr<std::unique_ptr<SurfaceTest>> Make(const TriangleMesh& mesh_O,
                                                           const SymmetrySearchParams& params) {
    std::vector<Eigen::Vector3d> samples_O = SampleMeshSurface(mesh_O, params.surface_samples);
    if (samples_O.empty()) return absl::InvalidArgumentError("part symmetry: the mesh has no surface");
    Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();
    for (const auto& p : samples_O) centroid_O += p;
    centroid_O /= static_cast<double>(samples_O.size());
    const double spacing_m = std::sqrt(mesh_O.SurfaceArea() / samples_O.size());
    const double tol_m = std::max(params.tolerance_rel * mesh_O.BoundsDiagonal(), 2.0 * spacing_m);
    return std::unique_ptr<SurfaceTest>(new SurfaceTest(std::move(samples_O), centroid_O, tol_m,  // NOLINT
                                                        params.outlier_fraction));
  }
  // Whether the turn X_OO' maps the surface onto itself (at most outlier_fraction of the samples off it).
  bool IsSymmetry(const Eigen::Isometry3d& X_OO) const {
    return OutlierFraction(index, samples_O, X_OO, tolerance_m, outlier_fraction) <= outlier_fraction;
  }

  const std::vector<Eigen::Vector3d> samples_O;
  const Eigen::Vector3d centroid_O;
  const double tolerance_m;
  const double outlier_fraction;
  const SampleIndex index;

 private:
  SurfaceTest(std::vector<Eigen::Vector3d> samples, const Eigen::Vector3d& centroid, double tol, double outliers)
      : samples_O(std::move(samples)), centroid_O(centroid), tolerance_m(tol), outlier_fraction(outliers),
        index(samples_O, tol) {}
};

}  // namespace

double RotationAngleBetween(const Eigen::Isometry3d& X_OA, const Eigen::Isometry3d& X_OB) {
  return RotationAngle(X_OA.linear().transpose() * X_OB.linear());
}

Eigen::Isometry3d TurnAboutAxis(const Eigen::Vector3d& axis_O, const Eigen::Vector3d& point_O, double angle_rad) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle_rad, axis_O.normalized()).toRotationMatrix();
  X.translation() = point_O - X.linear() * point_O;
  return X;
}

std::vector<Eigen::Vector3d> SampleMeshSurface(const TriangleMesh& mesh_O, int count) {
  std::vector<double> cumulative;
  double total = 0.0;
  for (const auto& t : mesh_O.triangles) {
    const Eigen::Vector3d& a = mesh_O.vertices[t[0]];
    total += 0.5 * (mesh_O.vertices[t[1]] - a).cross(mesh_O.vertices[t[2]] - a).norm();
    cumulative.push_back(total);
  }
  std::vector<Eigen::Vector3d> samples;
  if (!(total > 0) || count <= 0) return samples;
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  samples.reserve(count);
  for (int k = 0; k < count; ++k) {
    const double r = u01(rng) * total;
    const size_t i = std::min(cumulative.size() - 1,
                              static_cast<size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), r) -
                                                  cumulative.begin()));
    const auto& t = mesh_O.triangles[i];
    double s = u01(rng), v = u01(rng);
    if (s + v > 1.0) s = 1.0 - s, v = 1.0 - v;
    const Eigen::Vector3d& a = mesh_O.vertices[t[0]];
    samples.push_back(a + s * (mesh_O.vertices[t[1]] - a) + v * (mesh_O.vertices[t[2]] - a));
  }
  return samples;
}

double SymmetryOutlierFraction(const std::vector<Eigen::Vector3d>& samples_O, const Eigen::Isometry3d& X_OO,
                               double tolerance_m) {
  if (samples_O.empty() || !(tolerance_m > 0)) return 0.0;
  const SampleIndex index(samples_O, tolerance_m);
  return OutlierFraction(index, samples_O, X_OO, tolerance_m);
}

absl::StatusOr<PartSymmetries> FindPartSymmetries(const TriangleMesh& mesh_O, const SymmetrySearchParams& params) {
  absl::StatusOr<std::unique_ptr<SurfaceTest>> test = SurfaceTest::Make(mesh_O, params);
  if (!test.ok()) return test.status();
  const std::vector<Eigen::Vector3d>& samples_O = (*test)->samples_O;
  const SampleIndex& index = (*test)->index;
  const double tol_m = (*test)->tolerance_m;
  PartSymmetries out;
  out.centroid_O = (*test)->centroid_O;
  const auto is_symmetry = [&](const Eigen::Isometry3d& X) { return (*test)->IsSymmetry(X); };
  std::vector<Eigen::Isometry3d> generators;
  std::vector<Eigen::Isometry3d> group{Eigen::Isometry3d::Identity()};
  // A turn within 5 deg of one the group has already is not tested: the candidate axes 1 deg apart would otherwise
  // add near-copies of a half turn found (two half turns about axes a apart differ by 2a), whose products are
  // spurious small turns.
  const auto in_group = [&](const Eigen::Isometry3d& X) {
    return std::any_of(group.begin(), group.end(), [&](const Eigen::Isometry3d& e) {
      return RotationAngleBetween(e, X) < 5.0 * M_PI / 180.0;
    });
  };
  const size_t max_elements = 4 * static_cast<size_t>(params.continuous_samples);
  const std::vector<Eigen::Vector3d> axes = CandidateAxes(PrincipalAxes(samples_O, out.centroid_O));
  for (size_t k = 0; k < axes.size(); ++k) {
    const Eigen::Vector3d& axis_O = axes[k];
    const bool principal = k < 3;  // the others lie in a plane of equal moments: only a half turn can map it
    if (principal && !out.continuous_axis_O && is_symmetry(TurnAbout(axis_O, out.centroid_O, 1.0)) &&
        is_symmetry(TurnAbout(axis_O, out.centroid_O, 0.3))) {
      const TurnAxis t = RefineTurnAxis(index, samples_O, TurnAbout(axis_O, out.centroid_O, 1.0), tol_m,
                                        out.centroid_O);
      out.continuous_axis_O = t.axis_O;
      out.continuous_point_O = t.point_O;
      generators.push_back(TurnAbout(t.axis_O, t.point_O, 2.0 * M_PI / params.continuous_samples));
      group = CloseGroup(generators, max_elements);
      continue;
    }
    for (int n = principal ? params.max_order : 2; n >= 2; --n) {  // the highest order first: it implies its divisors
      const Eigen::Isometry3d X = TurnAbout(axis_O, out.centroid_O, 2.0 * M_PI / n);
      if (in_group(X) || !is_symmetry(X)) continue;
      const TurnAxis t = RefineTurnAxis(index, samples_O, X, tol_m, out.centroid_O);
      generators.push_back(TurnAbout(t.axis_O, t.point_O, 2.0 * M_PI / n));
      group = CloseGroup(generators, max_elements);
      out.description = out.description == "none" ? "" : out.description + ", ";
      out.description += absl::StrFormat("%d-fold about (%.2f %.2f %.2f)", n, axis_O.x(), axis_O.y(), axis_O.z());
      break;
    }
  }
  if (out.continuous_axis_O) {
    const Eigen::Vector3d& a = *out.continuous_axis_O;
    const std::string rest = out.description == "none" ? "" : ", " + out.description;
    out.description = absl::StrFormat("continuous about (%.2f %.2f %.2f)", a.x(), a.y(), a.z()) + rest;
  }
  out.elements = std::move(group);
  return out;
}

absl::StatusOr<std::vector<Eigen::Isometry3d>> FindTurnOvers(const TriangleMesh& mesh_O,
                                                             const SymmetrySearchParams& params) {
  absl::StatusOr<std::unique_ptr<SurfaceTest>> test = SurfaceTest::Make(mesh_O, params);
  if (!test.ok()) return test.status();
  const Eigen::Matrix3d axes_O = PrincipalAxes((*test)->samples_O, (*test)->centroid_O).eigenvectors();
  std::vector<Eigen::Isometry3d> turns;
  for (int i = 0; i < 3; ++i) {
    for (const double angle_rad : {M_PI, 0.5 * M_PI, 1.5 * M_PI}) {
      const Eigen::Isometry3d X_OO = TurnAbout(axes_O.col(i), (*test)->centroid_O, angle_rad);
      if (!(*test)->IsSymmetry(X_OO)) turns.push_back(X_OO);
    }
  }
  return turns;
}

PartSymmetries DeclaredSymmetries(const PartSymmetry& symmetry) {
  PartSymmetries out;
  out.centroid_O = symmetry.point_O;
  out.elements = symmetry.Elements(360);
  if (symmetry.kind == PartSymmetry::Kind::kContinuous) {
    out.continuous_axis_O = symmetry.axis_O.normalized();
    out.continuous_point_O = symmetry.point_O;
    out.description = "declared continuous";
  } else if (symmetry.kind == PartSymmetry::Kind::kDiscrete) {
    out.description = absl::StrFormat("declared %d-fold", symmetry.order);
  }
  return out;
}

}  // namespace binpick
