#pragma once
// TeachCoverage: how much of a taught part's reconstructed surface the scans saw, and the symmetry the seen surface
// suggests. A triangle of the surface is seen when a merged scan point lies within seen_distance_m of its centre;
// the rest is Poisson's closure of sides no scan saw. Coverage is the seen share of the surface area, overall and per
// face direction of O (+X, -X, +Y, -Y, +Z, -Z: the triangles whose outward normal is within 45 deg of the axis); a
// direction that (almost) no surface faces counts as unseen (Poisson may leave a side open rather than close it).
// Symmetry: for each principal axis of the seen points (through their centroid), the N-fold turns (N = 2, 3, 4, 6)
// and a continuous one (turns of 20, 45 and 90 deg all) that map the seen points onto themselves (at least
// symmetric_share of them within seen_distance_m of another); the strongest wins (continuous, then the highest N).
// Stateless free functions; thread-safe; deterministic.

#include <array>
#include <string>
#include <vector>

#include "engine/cloud/point_cloud.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition3d/part_model.h"

namespace binpick {

struct TeachCoverage {
  double seen_share = 0.0;                 // of the surface area
  std::array<double, 6> side_seen_share{};  // +X, -X, +Y, -Y, +Z, -Z of O
  std::vector<std::string> unseen_sides;   // sides below half seen, e.g. "-Z (12 % seen)"
};

// Coverage of mesh_O (O, metres) by cloud_O's points.
TeachCoverage MeasureTeachCoverage(const TriangleMesh& mesh_O, const PointCloud& cloud_O, double seen_distance_m);

struct EstimatedSymmetry {
  PartSymmetry symmetry;     // kNone when no turn maps the seen points onto themselves
  std::string description;   // "none", "4-fold about (0.00, 0.00, 1.00)", "continuous about (...)"
};

EstimatedSymmetry EstimateSymmetry(const PointCloud& cloud_O, double distance_m, double symmetric_share = 0.9);

}  // namespace binpick
