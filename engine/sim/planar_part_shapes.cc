#include "engine/sim/planar_part_shapes.h"

#include <cmath>

namespace binpick {
namespace {

constexpr double kMm = 1e-3;
constexpr double kThickness = 0.02;  // metres; the silhouette ignores it

// Box spanning [x0, x1] x [y0, y1] (metres) and z in [0, kThickness], appended to the mesh.
void AppendBox(TriangleMesh* mesh, double x0, double x1, double y0, double y1) {
  TriangleMesh box = MakeBoxMesh(Eigen::Vector3d(x1 - x0, y1 - y0, kThickness));
  box.Transform(Eigen::Isometry3d(Eigen::Translation3d(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * kThickness)));
  mesh->Append(box);
}

std::vector<cv::Point2d> Mm(std::initializer_list<cv::Point2d> pts) {
  std::vector<cv::Point2d> out;
  for (const cv::Point2d& p : pts) out.push_back(p * kMm);
  return out;
}

}  // namespace

PlanarShape MakeLPipeJointShape() {
  PlanarShape s;
  s.name = "l_pipe_joint";
  s.rings.push_back(Mm({{-35, -35}, {35, -35}, {35, -9}, {-9, -9}, {-9, 35}, {-35, 35}}));
  AppendBox(&s.mesh_O, -35 * kMm, 35 * kMm, -35 * kMm, -9 * kMm);
  AppendBox(&s.mesh_O, -35 * kMm, -9 * kMm, -9 * kMm, 35 * kMm);
  s.chiral = false;  // symmetric about its diagonal
  return s;
}

PlanarShape MakeTBracketShape() {
  PlanarShape s;
  s.name = "t_bracket";
  // Bar x in [-40, 40], y in [0, 20]; stem x in [-22, -2], y in [-60, 0] (mm).
  s.rings.push_back(Mm({{-22, -60}, {-2, -60}, {-2, 0}, {40, 0}, {40, 20}, {-40, 20}, {-40, 0}, {-22, 0}}));
  AppendBox(&s.mesh_O, -40 * kMm, 40 * kMm, 0, 20 * kMm);
  AppendBox(&s.mesh_O, -22 * kMm, -2 * kMm, -60 * kMm, 0);
  s.chiral = true;
  return s;
}

PlanarShape MakeNotchedWasherShape() {
  PlanarShape s;
  s.name = "notched_washer";
  const double r_out = 25 * kMm, r_notch = 19 * kMm, r_in = 10 * kMm;
  const double half_notch = 12.0 * M_PI / 180.0;
  const int n = 120;  // segments over the full circle; the notch edges fall on segment boundaries (3 deg steps)
  std::vector<cv::Point2d> outer, hole;
  TriangleMesh& m = s.mesh_O;
  for (int i = 0; i < n; ++i) {
    const double a0 = 2.0 * M_PI * i / n, a1 = 2.0 * M_PI * (i + 1) / n;
    const double mid = std::remainder(0.5 * (a0 + a1), 2.0 * M_PI);
    const double r = std::abs(mid) < half_notch ? r_notch : r_out;
    // Outline: the arc of this segment at radius r, with radial steps where r changes.
    outer.emplace_back(r * std::cos(a0), r * std::sin(a0));
    outer.emplace_back(r * std::cos(a1), r * std::sin(a1));
    hole.emplace_back(r_in * std::cos(-a0), r_in * std::sin(-a0));  // clockwise
    // Mesh: top face quad (inner a0, outer a0, outer a1, inner a1) at z = kThickness, bottom face at z = 0.
    for (double z : {0.0, kThickness}) {
      const auto base = static_cast<int32_t>(m.vertices.size());
      m.vertices.emplace_back(r_in * std::cos(a0), r_in * std::sin(a0), z);
      m.vertices.emplace_back(r * std::cos(a0), r * std::sin(a0), z);
      m.vertices.emplace_back(r * std::cos(a1), r * std::sin(a1), z);
      m.vertices.emplace_back(r_in * std::cos(a1), r_in * std::sin(a1), z);
      if (z > 0) {
        m.triangles.push_back({base, base + 1, base + 2});
        m.triangles.push_back({base, base + 2, base + 3});
      } else {
        m.triangles.push_back({base, base + 2, base + 1});
        m.triangles.push_back({base, base + 3, base + 2});
      }
    }
  }
  // Drop consecutive duplicates in the outline (segment ends shared with the next segment's start).
  std::vector<cv::Point2d> dedup;
  for (const cv::Point2d& p : outer) {
    if (dedup.empty() || cv::norm(dedup.back() - p) > 1e-12) dedup.push_back(p);
  }
  if (cv::norm(dedup.front() - dedup.back()) < 1e-12) dedup.pop_back();
  s.rings.push_back(dedup);
  s.rings.push_back(hole);
  s.chiral = false;
  return s;
}

std::vector<PlanarShape> MakeAllPlanarTestShapes() {
  return {MakeLPipeJointShape(), MakeTBracketShape(), MakeNotchedWasherShape()};
}

}  // namespace binpick
