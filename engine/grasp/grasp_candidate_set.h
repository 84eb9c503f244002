#pragma once
// Stage 1 of the grasp planner: the candidates. Every (instance, grasp point, symmetric variant) gives one TCP pose
// X_WT = X_WO * X_OG * X_GT; instances are taken best recognition score first (stable for ties), and only the
// best max_instances are planned (0 = all). The height range of the planned candidates' grasp points normalises
// the height term of the score. Free function; thread-safe; deterministic.

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "engine/grasp/grasp_candidates.h"
#include "engine/grasp/grasp_plan.h"

namespace binpick {

// One TCP pose to test.
struct GraspPoseCandidate {
  GraspCandidateKey key;
  int rank = 0;           // of its instance, 0 = best score
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  double height_m = 0.0;  // of the grasp point G along up_W (its part's height in the pile)
};

struct GraspCandidateSet {
  std::vector<GraspPoseCandidate> candidates;  // by instance rank, then grasp point, then variant
  int planned = 0;                             // instances of rank < planned are planned
  double height_min_m = INFINITY;              // over the planned candidates
  double height_max_m = -INFINITY;
};

// The candidates of `instances` (poses X_WO) and `grasp_points` (X_OG with symmetry) for a TCP at X_GT; up_W unit.
GraspCandidateSet EnumerateGraspCandidates(const std::vector<InstancePose>& instances,
                                           const std::vector<GraspPointModel>& grasp_points,
                                           const Eigen::Isometry3d& X_GT, const Eigen::Vector3d& up_W,
                                           int max_instances);

}  // namespace binpick
