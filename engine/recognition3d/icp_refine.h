#pragma once
// Point-to-plane ICP of a part model against a prepared scene, coarse to fine: at each level, every model refine
// point that is visible from the sensor at the current pose (precomputed self-visibility) is paired with its
// nearest scene point within the level's distance (and with a compatible normal), and the 6-DoF update minimising
// the point-to-plane residuals (scene normals) is solved in closed form (6x6 normal equations, small-angle
// linearisation, Huber-like weights). Hand-written on the PointGrid: it runs for several hypotheses per scene and
// per-call PCL registration setup (KD-tree build over the whole scene) dominated in a first measurement.
// Stateless free function; thread-safe; deterministic.

#include <vector>

#include <Eigen/Geometry>

#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/part_model.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {

struct IcpParams {
  std::vector<double> max_distance_rel = {0.08, 0.04, 0.02, 0.01};  // correspondence distance per level (of diameter)
  int iterations_per_level = 6;
  double min_normal_dot = 0.5;     // cosine between the transformed model normal and the scene normal
  double convergence_m = 1e-5;     // a level ends when the update moves points less than this
  int min_correspondences = 12;    // fewer: stop and report not converged
  // Weight of a point-to-point term next to point-to-plane: on a flat face seen alone (a plate lying flat), the
  // plane leaves the in-plane shift and turn free and only the outline's point-to-point pull fixes them.
  double point_to_point_weight = 0.1;
};

struct IcpResult {
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();  // refined pose of O in S
  double rms_m = 0.0;              // point-to-plane RMS of the last iteration's correspondences (metres)
  int correspondences = 0;         // of the last iteration
  int iterations = 0;
  bool ok = false;                 // false when too few correspondences were found (pose left as it was then)
};

// Refines X_SO_init. scene_S: prepared points with normals toward the sensor; grid_S: a PointGrid over
// scene_S.points whose cell is at least the largest correspondence distance; viewpoint_S: sensor origin in S.
IcpResult RefinePointToPlane(const PartModel& model, const Eigen::Isometry3d& X_SO_init, const PointCloud& scene_S,
                             const PointGrid& grid_S, const Eigen::Vector3f& viewpoint_S, const IcpParams& params = {});

}  // namespace binpick
