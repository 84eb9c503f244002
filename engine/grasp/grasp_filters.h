#pragma once
// Stage 2 of the grasp planner: the cheap per-candidate filters, in order: not planned (its instance is beyond
// max_instances, or the deadline passed before it: NOT_PLANNED), the instance's recognition confidence
// (LOW_CONFIDENCE) and the kinematic limit on the approach tilt from world vertical (TILT). Free functions;
// thread-safe; deterministic.

#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "engine/grasp/grasp_plan.h"

namespace binpick {

// Why a candidate is rejected, with the measured and allowed values.
struct CandidateRejection {
  GraspRejection reason = GraspRejection::kUnspecified;
  std::string detail;
};

// Angle between the approach axis +Z_T of X_WT and down_W (unit), radians in [0, pi].
double ApproachTilt(const Eigen::Isometry3d& X_WT, const Eigen::Vector3d& down_W);

// The first filter a candidate fails (nullopt: it passes all). rank: of its instance (best first); planned: the
// instances of rank < planned are planned; tilt_rad: ApproachTilt of the candidate.
std::optional<CandidateRejection> FilterCandidate(int rank, int planned, bool deadline_passed, double instance_score,
                                                  double tilt_rad, const GraspPlannerParams& params);

}  // namespace binpick
