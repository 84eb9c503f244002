#pragma once
// Test parts for 3D recognition (metres, frame O), shared by the recognition tests and tests/bench/eval_3d.cc:
// an L-shaped elbow of square section and a hollow pipe elbow (asymmetric), an angle bracket with a tab, with or
// without holes (asymmetric) and a stepped shaft (continuous rotational symmetry about +Z through the origin). Header-only; pure functions.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>
#include <string>

#include <Eigen/Geometry>

#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition3d/part_model.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick::testing_parts {

inline TriangleMesh BoxAt(const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
  TriangleMesh box = MakeBoxMesh(size);
  box.Transform(Eigen::Isometry3d(Eigen::Translation3d(centre)));
  return box;
}

// Closed cylinder about +Z from z0 to z1, radius r, `segments` facets, outward CCW triangles.
inline TriangleMesh Cylinder(double r, double z0, double z1, int segments = 48) {
  TriangleMesh m;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z0);
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z1);
  }
  const int c0 = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, z0);
  m.vertices.emplace_back(0, 0, z1);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.push_back({b0, b1, t1});
    m.triangles.push_back({b0, t1, t0});
    m.triangles.push_back({c0, b1, b0});      // bottom, facing -z
    m.triangles.push_back({c0 + 1, t0, t1});  // top, facing +z
  }
  return m;
}

// Appends triangle (a, b, c), counter-clockwise = outward, with its own three vertices.
inline void AddTriangle(TriangleMesh* m, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const int32_t i = static_cast<int32_t>(m->vertices.size());
  m->vertices.insert(m->vertices.end(), {a, b, c});
  m->triangles.push_back({i, i + 1, i + 2});
}

// A plate in its own frame: x in [0, nx * cell], y in [0, ny * cell], z in [0, thickness], with a round through
// hole of radius hole_r in the centre of every cell (i, j) listed in `holes`. Each cell's top and bottom are a
// ring between its square and its hole (16 segments, so the square's corners are ring vertices); holes have an
// inner wall. Not welded (vertices per triangle), which sampling and ray casting do not need.
inline TriangleMesh PlateWithHoles(int nx, int ny, double cell, double thickness, double hole_r,
                                   const std::vector<std::pair<int, int>>& holes) {
  TriangleMesh m;
  const Eigen::Vector3d up(0, 0, thickness);
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector3d c((i + 0.5) * cell, (j + 0.5) * cell, 0.0);
      if (std::find(holes.begin(), holes.end(), std::make_pair(i, j)) == holes.end()) {
        const Eigen::Vector3d a = c + Eigen::Vector3d(-0.5 * cell, -0.5 * cell, 0), b = c + Eigen::Vector3d(0.5 * cell, -0.5 * cell, 0),
                              d = c + Eigen::Vector3d(0.5 * cell, 0.5 * cell, 0), e = c + Eigen::Vector3d(-0.5 * cell, 0.5 * cell, 0);
        AddTriangle(&m, a + up, b + up, d + up), AddTriangle(&m, a + up, d + up, e + up);
        AddTriangle(&m, a, d, b), AddTriangle(&m, a, e, d);
        continue;
      }
      constexpr int kSegments = 16;
      for (int k = 0; k < kSegments; ++k) {
        const double t0 = 2.0 * M_PI * k / kSegments, t1 = 2.0 * M_PI * (k + 1) / kSegments;
        const Eigen::Vector3d r0(std::cos(t0), std::sin(t0), 0), r1(std::cos(t1), std::sin(t1), 0);
        const Eigen::Vector3d in0 = c + hole_r * r0, in1 = c + hole_r * r1;
        const Eigen::Vector3d out0 = c + 0.5 * cell * r0 / std::max(std::abs(r0.x()), std::abs(r0.y()));
        const Eigen::Vector3d out1 = c + 0.5 * cell * r1 / std::max(std::abs(r1.x()), std::abs(r1.y()));
        AddTriangle(&m, in0 + up, out0 + up, out1 + up), AddTriangle(&m, in0 + up, out1 + up, in1 + up);  // top
        AddTriangle(&m, in0, out1, out0), AddTriangle(&m, in0, in1, out1);                              // bottom
        AddTriangle(&m, in0, in0 + up, in1 + up), AddTriangle(&m, in0, in1 + up, in1);                  // hole wall
      }
    }
  }
  // The four outer sides.
  const double X = nx * cell, Y = ny * cell;
  const Eigen::Vector3d p00(0, 0, 0), p10(X, 0, 0), p11(X, Y, 0), p01(0, Y, 0);
  const auto side = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {  // outward when a -> b runs CCW seen from +z
    AddTriangle(&m, a, b, b + up), AddTriangle(&m, a, b + up, a + up);
  };
  side(p00, p10), side(p10, p11), side(p11, p01), side(p01, p00);
  return m;
}

// Pipe elbow: a tube of outer radius r_out and inner radius r_in swept along a straight leg of length `leg`, a
// 90-degree bend of radius `bend` and another leg, in the XY plane (bend centre at the origin), open ends as
// annuli. Hollow, so its ends show the inner wall. Not symmetric once the legs differ.
inline TriangleMesh PipeElbow(double r_out = 0.014, double r_in = 0.010, double bend = 0.040, double leg_a = 0.035,
                              double leg_b = 0.020, int segments = 32) {
  std::vector<Eigen::Vector3d> path, tangent;
  for (int i = 0; i <= 4; ++i) path.emplace_back(bend, -leg_a + leg_a * i / 4.0, 0), tangent.emplace_back(0, 1, 0);
  for (int i = 1; i <= 12; ++i) {
    const double phi = 0.5 * M_PI * i / 12.0;
    path.emplace_back(bend * std::cos(phi), bend * std::sin(phi), 0), tangent.emplace_back(-std::sin(phi), std::cos(phi), 0);
  }
  for (int i = 1; i <= 4; ++i) path.emplace_back(-leg_b * i / 4.0, bend, 0), tangent.emplace_back(-1, 0, 0);
  const Eigen::Vector3d n(0, 0, 1);
  const auto ring = [&](size_t i, int k, double r) {
    const double a = 2.0 * M_PI * k / segments;
    const Eigen::Vector3d b = tangent[i].cross(n);
    return Eigen::Vector3d(path[i] + r * (std::cos(a) * n + std::sin(a) * b));
  };
  TriangleMesh m;
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    for (int k = 0; k < segments; ++k) {
      AddTriangle(&m, ring(i, k, r_out), ring(i, k + 1, r_out), ring(i + 1, k + 1, r_out));
      AddTriangle(&m, ring(i, k, r_out), ring(i + 1, k + 1, r_out), ring(i + 1, k, r_out));
      AddTriangle(&m, ring(i, k, r_in), ring(i + 1, k + 1, r_in), ring(i, k + 1, r_in));
      AddTriangle(&m, ring(i, k, r_in), ring(i + 1, k, r_in), ring(i + 1, k + 1, r_in));
    }
  }
  const size_t last = path.size() - 1;
  for (int k = 0; k < segments; ++k) {
    AddTriangle(&m, ring(last, k, r_in), ring(last, k, r_out), ring(last, k + 1, r_out));  // end cap, faces +t
    AddTriangle(&m, ring(last, k, r_in), ring(last, k + 1, r_out), ring(last, k + 1, r_in));
    AddTriangle(&m, ring(0, k, r_in), ring(0, k + 1, r_out), ring(0, k, r_out));  // start cap, faces -t
    AddTriangle(&m, ring(0, k, r_in), ring(0, k + 1, r_in), ring(0, k + 1, r_out));
  }
  return m;
}

// L-shaped elbow, legs 80 and 50 mm (outer), 25 x 25 mm section: clearly not symmetric.
inline TriangleMesh Elbow() {
  TriangleMesh m = BoxAt({0.08, 0.025, 0.025}, {0.0, 0.0, 0.0});
  m.Append(BoxAt({0.025, 0.025, 0.025}, {0.0275, 0.025, 0.0}));
  return m;
}

// Angle bracket: 90 x 50 x 6 mm base, 6 x 50 x 40 mm upright at one end, 20 x 12 x 10 mm tab off-centre.
inline TriangleMesh Bracket() {
  TriangleMesh m = BoxAt({0.09, 0.05, 0.006}, {0.0, 0.0, 0.003});
  m.Append(BoxAt({0.006, 0.05, 0.04}, {-0.042, 0.0, 0.026}));
  m.Append(BoxAt({0.02, 0.012, 0.01}, {0.02, 0.012, 0.011}));
  return m;
}

// Angle bracket with holes: the same outline as Bracket() (90 x 50 x 6 mm base, 6 x 50 mm upright 40 mm above the
// base, the off-centre tab), with three 8 mm holes through the base and one through the upright.
inline TriangleMesh BracketWithHoles() {
  TriangleMesh base = PlateWithHoles(9, 5, 0.010, 0.006, 0.004, {{2, 1}, {2, 3}, {7, 1}});
  base.Transform(Eigen::Isometry3d(Eigen::Translation3d(-0.045, -0.025, 0.0)));
  // Upright: a 4 x 5 cell plate (40 high, 50 wide) stood up: its x runs up (+Z), its z (thickness) toward -X.
  TriangleMesh upright = PlateWithHoles(4, 5, 0.010, 0.006, 0.004, {{2, 2}});
  Eigen::Isometry3d X_OU = Eigen::Isometry3d::Identity();
  X_OU.linear() << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  X_OU.translation() = Eigen::Vector3d(-0.039, -0.025, 0.006);
  upright.Transform(X_OU);
  base.Append(upright);
  base.Append(BoxAt({0.02, 0.012, 0.01}, {0.02, 0.012, 0.011}));
  return base;
}

// Stepped shaft: r 20 mm x 50 mm, r 10 mm x 20 mm on top; symmetric about +Z through the origin.
inline TriangleMesh Shaft() {
  TriangleMesh m = Cylinder(0.02, 0.0, 0.05);
  m.Append(Cylinder(0.01, 0.05, 0.07, 32));
  return m;
}

inline PartSymmetry ShaftSymmetry() {
  PartSymmetry s;
  s.kind = PartSymmetry::Kind::kContinuous;
  s.axis_O = Eigen::Vector3d::UnitZ();
  return s;
}

// The inside of a synthetic bin as a box in S, `wall_margin_m` clear of the walls and from `floor_z_m` above the
// floor (negative: the floor is inside), what a cell's bin ROI gives the detector. inner_size_m must be the
// scene's (SyntheticBinParams default: 0.40 x 0.30 x 0.20).
inline Eigen::AlignedBox3d BinInteriorRoi_S(const Eigen::Isometry3d& X_WS, const Eigen::Isometry3d& X_WB,
                                            const Eigen::Vector3d& inner_size_m, double wall_margin_m,
                                            double floor_z_m) {
  const double margin_m = wall_margin_m;
  const Eigen::Isometry3d X_SB = X_WS.inverse() * X_WB;
  const Eigen::AlignedBox3d box_B(Eigen::Vector3d(-0.5 * inner_size_m.x() + margin_m, -0.5 * inner_size_m.y() + margin_m,
                                                  floor_z_m),
                                  Eigen::Vector3d(0.5 * inner_size_m.x() - margin_m, 0.5 * inner_size_m.y() - margin_m,
                                                  inner_size_m.z() + 0.1));
  Eigen::AlignedBox3d box_S;
  for (int c = 0; c < 8; ++c) box_S.extend(X_SB * box_B.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  return box_S;
}

// ADD-S (metres): mean distance from each model refine point at X_SO_est to the nearest one at X_SO_gt. Exact up
// to one diameter; poses farther apart return a lower bound above the diameter (the mean distance is at least the
// distance between the two point sets' centroids less the set's radius about its centroid).
inline double AddS(const PartModel& model, const Eigen::Isometry3d& X_SO_est, const Eigen::Isometry3d& X_SO_gt) {
  const auto& pts = model.refine_points_O();
  Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();
  for (const auto& p : pts) centroid_O += p.cast<double>();
  centroid_O /= std::max<size_t>(1, pts.size());
  double radius = 0.0;
  for (const auto& p : pts) radius = std::max(radius, (p.cast<double>() - centroid_O).norm());
  const double bound = (X_SO_est * centroid_O - X_SO_gt * centroid_O).norm() - radius;
  if (bound > model.diameter_m()) return bound;
  std::vector<Eigen::Vector3f> gt(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) gt[i] = X_SO_gt.cast<float>() * pts[i];
  const float r = 0.05f * static_cast<float>(model.diameter_m());
  const PointGrid grid(&gt, r);
  double sum = 0.0;
  for (const auto& p : pts) {
    const Eigen::Vector3f q = X_SO_est.cast<float>() * p;
    float d2;
    if (grid.Nearest(q, r, &d2) < 0) {
      d2 = std::numeric_limits<float>::max();
      for (const auto& g : gt) d2 = std::min(d2, (g - q).squaredNorm());
    }
    sum += std::sqrt(d2);
  }
  return pts.empty() ? 0.0 : sum / pts.size();
}

}  // namespace binpick::testing_parts
