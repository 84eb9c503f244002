#include "engine/recognition3d/part_symmetry.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <utility>

#include <Eigen/Eigenvalues>

#include "absl/strings/str_format.h"
#include "engine/mesh/embree_scene.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {
namespace {

Eigen::Isometry3d TurnAbout(const Eigen::Vector3d& axis_O, const Eigen::Vector3d& centroid_O, double angle_rad) {
  return TurnAboutAxis(axis_O, centroid_O, angle_rad);
}

// A surface sample: the point and the unit normal of its triangle (zero for a degenerate one).
struct SurfaceSample {
  Eigen::Vector3d p_O;
  Eigen::Vector3f n_O;
};

// Area-weighted samples of the triangles of mesh_O, `count` of them, from a fixed seed.
std::vector<SurfaceSample> SampleTriangles(const TriangleMesh& mesh_O, int count) {
  std::vector<double> cumulative;
  double total = 0.0;
  for (const auto& t : mesh_O.triangles) {
    const Eigen::Vector3d& a = mesh_O.vertices[t[0]];
    total += 0.5 * (mesh_O.vertices[t[1]] - a).cross(mesh_O.vertices[t[2]] - a).norm();
    cumulative.push_back(total);
  }
  std::vector<SurfaceSample> samples;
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
    const Eigen::Vector3d e1 = mesh_O.vertices[t[1]] - a, e2 = mesh_O.vertices[t[2]] - a;
    const Eigen::Vector3d n = e1.cross(e2);
    const double n_norm = n.norm();
    const Eigen::Vector3f n_O = n_norm > 0 ? Eigen::Vector3f((n / n_norm).cast<float>()) : Eigen::Vector3f::Zero();
    samples.push_back({a + s * e1 + v * e2, n_O});
  }
  return samples;
}

// 256 directions spread evenly over the sphere (a Fibonacci lattice: none along an axis, so no ray runs along a
// box's edge or face).
std::vector<Eigen::Vector3f> EscapeDirections() {
  constexpr int kCount = 256;
  const double golden_rad = M_PI * (3.0 - std::sqrt(5.0));
  std::vector<Eigen::Vector3f> dirs;
  for (int k = 0; k < kCount; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / kCount;
    const double r = std::sqrt(1.0 - z * z);
    dirs.emplace_back(static_cast<float>(r * std::cos(golden_rad * k)),
                      static_cast<float>(r * std::sin(golden_rad * k)), static_cast<float>(z));
  }
  return dirs;
}

// Whether a sensor outside the part could see the sample: from the sample nudged off its face by nudge_m (to either
// side: a mesh's winding may be wrong), a ray along the face normal or along one of `directions` on that side leaves
// the mesh without hitting it. A face inside the solid (the shared face of two boxes appended) has the solid on both
// sides, so every ray from it hits the mesh; a point of a closed cavity neither. A degenerate face's sample is kept.
bool SeenFromOutside(const EmbreeScene& scene, const std::vector<Eigen::Vector3f>& directions, const SurfaceSample& s,
                     float nudge_m) {
  if (s.n_O.isZero()) return true;
  for (const float side : {1.0f, -1.0f}) {
    const Eigen::Vector3f n = side * s.n_O;
    Ray ray;
    ray.origin_F = s.p_O.cast<float>() + nudge_m * n;
    ray.direction_F = n;
    if (!scene.Occluded(ray)) return true;
    for (const Eigen::Vector3f& d : directions) {
      if (d.dot(n) <= 0.0f) continue;  // back through the face itself
      ray.direction_F = d;
      if (!scene.Occluded(ray)) return true;
    }
  }
  return false;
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

// The axis of the turn X (a symmetry found on a coarse axis) made exact: rounds of nearest sample pairs and the least
// squares rigid fit (Kabsch), on at most 5000 of the samples (evenly strided) until it converges, then 5 rounds on all
// of them; the axis and its point nearest the centroid are taken from the fit.
struct TurnAxis {
  Eigen::Vector3d axis_O, point_O;
};
TurnAxis RefineTurnAxis(const SampleIndex& index, const std::vector<Eigen::Vector3d>& samples_O,
                        const Eigen::Isometry3d& X, double tolerance_m, const Eigen::Vector3d& centroid_O) {
  const PointGrid& grid = index.grid;
  const std::vector<Eigen::Vector3f>& points = index.points;
  Eigen::Isometry3d X_fit = X;
  const size_t subset_stride = std::max<size_t>(1, samples_O.size() / 5000);
  for (int round = 0; round < 45; ++round) {
    const size_t stride = round < 40 ? subset_stride : 1;  // the last rounds on every sample
    Eigen::Matrix3Xd from(3, samples_O.size() / stride + 1), to(3, samples_O.size() / stride + 1);
    int n = 0;
    for (size_t k = 0; k < samples_O.size(); k += stride) {
      const Eigen::Vector3d q = X_fit * samples_O[k];
      const int32_t nearest = grid.Nearest(q.cast<float>(), static_cast<float>(tolerance_m));
      if (nearest < 0) continue;
      from.col(n) = q, to.col(n) = points[nearest].cast<double>(), ++n;
    }
    if (n < 3) break;
    const Eigen::Matrix4d T = Eigen::umeyama(from.leftCols(n), to.leftCols(n), false);
    X_fit = Eigen::Isometry3d(T) * X_fit;
    const double moved_rad = Eigen::AngleAxisd(T.topLeftCorner<3, 3>()).angle();
    if (moved_rad < 1e-6 && T.topRightCorner<3, 1>().norm() < 1e-7) round = std::max(round, 39);  // converged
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

// Adds X to `group` unless an element with the same rotation (within 0.25 deg) is there already; false when it was
// there. The generators' axes are fitted to samples, a few 1e-4 rad off: products of two half turns about nearly
// perpendicular axes are a half turn within that, and a tighter match would add their near-copies without end (a
// continuous symmetry's samples are 1 deg apart).
bool AddElement(const Eigen::Isometry3d& X, std::vector<Eigen::Isometry3d>* group) {
  for (const auto& e : *group) {
    if (RotationAngleBetween(e, X) < 0.25 * M_PI / 180.0) return false;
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
    std::vector<Eigen::Vector3d> samples_O = SampleOuterSurface(mesh_O, params.surface_samples);
    if (samples_O.empty()) return absl::InvalidArgumentError("part symmetry: the mesh has no surface");
    Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();
    for (const auto& p : samples_O) centroid_O += p;
    centroid_O /= static_cast<double>(samples_O.size());
    // The spacing of all samples drawn: those kept (the outer surface) are as dense.
    const double spacing_m = std::sqrt(mesh_O.SurfaceArea() / std::max(1, params.surface_samples));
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
  std::vector<Eigen::Vector3d> samples;
  for (const SurfaceSample& s : SampleTriangles(mesh_O, count)) samples.push_back(s.p_O);
  return samples;
}

std::vector<Eigen::Vector3d> SampleOuterSurface(const TriangleMesh& mesh_O, int count) {
  const std::vector<SurfaceSample> all = SampleTriangles(mesh_O, count);
  std::vector<Eigen::Vector3d> outer;
  absl::StatusOr<EmbreeScene> scene = EmbreeScene::Build({EmbreeSceneMesh{&mesh_O}});
  if (!scene.ok()) {  // a mesh Embree refuses (non-finite vertices): every sample kept
    for (const SurfaceSample& s : all) outer.push_back(s.p_O);
    return outer;
  }
  const std::vector<Eigen::Vector3f> directions = EscapeDirections();
  const float nudge_m = static_cast<float>(std::max(1e-4 * mesh_O.BoundsDiagonal(), 1e-6));
  for (const SurfaceSample& s : all) {
    if (SeenFromOutside(*scene, directions, s, nudge_m)) outer.push_back(s.p_O);
  }
  return outer;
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
                                                             const PartSymmetries& symmetries,
                                                             const SymmetrySearchParams& params) {
  absl::StatusOr<std::unique_ptr<SurfaceTest>> test = SurfaceTest::Make(mesh_O, params);
  if (!test.ok()) return test.status();
  const Eigen::Matrix3d axes_O = PrincipalAxes((*test)->samples_O, (*test)->centroid_O).eigenvectors();
  // A turn within 5 deg of a symmetry found is that symmetry: the principal axes of the samples are a fraction of a
  // degree off the true ones (a 60 x 40 x 20 mm box's long axis 0.7 deg), which at the ends of a long part moves the
  // turned surface beyond the tolerance; the elements' axes were fitted to the surface.
  const auto is_element = [&](const Eigen::Isometry3d& X_OO) {
    return std::any_of(symmetries.elements.begin(), symmetries.elements.end(), [&](const Eigen::Isometry3d& e) {
      return RotationAngleBetween(e, X_OO) < 5.0 * M_PI / 180.0;
    });
  };
  std::vector<Eigen::Isometry3d> turns;
  for (int i = 0; i < 3; ++i) {
    for (const double angle_rad : {M_PI, 0.5 * M_PI, 1.5 * M_PI}) {
      const Eigen::Isometry3d X_OO = TurnAbout(axes_O.col(i), (*test)->centroid_O, angle_rad);
      if (!is_element(X_OO) && !(*test)->IsSymmetry(X_OO)) turns.push_back(X_OO);
    }
  }
  return turns;
}

absl::StatusOr<std::vector<Eigen::Isometry3d>> FindTurnOvers(const TriangleMesh& mesh_O,
                                                             const SymmetrySearchParams& params) {
  absl::StatusOr<PartSymmetries> symmetries = FindPartSymmetries(mesh_O, params);
  if (!symmetries.ok()) return symmetries.status();
  return FindTurnOvers(mesh_O, *symmetries, params);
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
