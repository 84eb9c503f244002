#pragma once
// The 2D path's grasp filter: of the ranked grasp candidates on parts lying on a belt, a grasp whose approach
// (+Z_T) does not point down within the cell's tilt limit (a grasp on the face the part lies on, or a steep one)
// is refused (TILT), as the 3D planner does, and so is a grasp the cell just reported as failed at the same place
// (RECENTLY_FAILED, engine/pick/failure_memory.h). Free functions; thread-safe.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "engine/grasp/grasp_candidates.h"
#include "engine/pick/failure_memory.h"
#include "engine/pick/pick_result.h"

namespace binpick {

// Angle of the approach axis +Z_T of X_WT from world down (-Z_W), radians in [0, pi].
double ApproachTiltRad(const Eigen::Isometry3d& X_WT);

struct BeltGraspFilterResult {
  std::vector<GraspCandidate> kept;       // in the candidates' order
  std::vector<PickRejection> rejections;  // in the candidates' order, with X_WT and the grasp point's name
};

// Filters `ranked` (RankGraspCandidates over grasp_points) by the tilt limit (max_tilt_rad, with 1e-9 rad of
// slack) and the recent failures of part `part_name` (ages from now_us).
BeltGraspFilterResult FilterBeltGrasps(const std::vector<GraspCandidate>& ranked,
                                       const std::vector<GraspPointModel>& grasp_points, double max_tilt_rad,
                                       const std::string& part_name, const std::vector<RecentFailure>& failures,
                                       int64_t now_us);

}  // namespace binpick
