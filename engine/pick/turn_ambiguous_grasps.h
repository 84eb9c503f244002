#pragma once
// Grasps on a part seen so that a turn of it is invisible (ambiguous by nature: a bracket seen only on its upright
// face looks the same turned half about that face's normal, its hidden base elsewhere; Detection::
// turn_alternatives_X_SO). The grasp is only as sure as the pose when it lands on the part the same way at every
// pose the view allows: of each planned grasp on such an instance, the grasp frame X_WG = X_WT * X_GT^-1 must
// coincide (within kTurnSameGraspM / kTurnSameGraspRad) with one of the part's grasp frames (any grasp point, any
// of its symmetric variants) posed at every alternative X_WO'. Grasps that do not are moved to the rejections as
// LOW_CONFIDENCE, saying why; the plan's verdict follows what is left. Free function; thread-safe.

#include <vector>

#include <Eigen/Geometry>

#include "engine/grasp/grasp_candidates.h"
#include "engine/grasp/grasp_plan.h"

namespace binpick {

inline constexpr double kTurnSameGraspM = 0.001;  // grasp frames this close count as one
inline constexpr double kTurnSameGraspRad = 2.0 * 3.14159265358979323846 / 180.0;

// alternatives_X_WO[i]: the turn alternatives of plan instance i (W; empty: the pose is not turn-ambiguous).
void KeepGraspsTheSameUnderTurns(const std::vector<std::vector<Eigen::Isometry3d>>& alternatives_X_WO,
                                 const std::vector<GraspPointModel>& grasp_points, const Eigen::Isometry3d& X_GT,
                                 GraspPlan* plan);

}  // namespace binpick
