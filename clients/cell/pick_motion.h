#pragma once
// The robot side of one grasp (seed 000's "move" step): approach, grasp, retreat and place, as robot commands.
// Uses the caller's robot; not thread-safe.

#include <functional>
#include <string>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "clients/cell/cell_loop_options.h"
#include "clients/cell/robot_driver.h"

namespace binpick::cell {

// How one grasp was executed.
struct PickMotionResult {
  absl::Status status;        // OK, or the robot command that failed (no command was sent after it)
  std::string step;           // the last command tried ("move to grasp", "gripper close", ...): the failed one
  bool held_nothing = false;  // the robot reported an empty gripper after the retreat (the place moves skipped)
};

// The TCP poses in W of one pick motion (see RunPickMotion).
struct PickMotionPoses {
  Eigen::Isometry3d X_WT_pre;          // X_WT backed off pre_grasp_offset_m along -Z_T
  Eigen::Isometry3d X_WT;              // the grasp
  Eigen::Isometry3d X_WT_retreat;      // retreat_height_m above X_WT along +Z_W
  Eigen::Isometry3d X_WT_above_place;  // retreat_height_m above X_W_place
  Eigen::Isometry3d X_W_place;
};
PickMotionPoses PickPoses(const Eigen::Isometry3d& X_WT, const CellLoopOptions& options);

// CheckMove (move_check.h) on every pose of the pick motion for X_WT under options.workspace, in the order they
// would be sent; the first refusal names its pose ("move refused: pre-grasp at ...").
absl::Status CheckPickMotion(const Eigen::Isometry3d& X_WT, const CellLoopOptions& options);

// Executes the grasp whose TCP pose in W is X_WT: MoveJ to the pre-grasp (X_WT backed off pre_grasp_offset_m along
// -Z_T), MoveL into X_WT, close (suction on), MoveL up retreat_height_m along +Z_W; unless the gripper is then
// empty: MoveJ to retreat_height_m above X_W_place, MoveL onto it; open (suction off); unless empty, MoveL back
// up. approach_speed for the free moves, contact_speed for the moves into the grasp and onto the place pose.
// A command that fails with Unavailable (link lost) is sent again each time `relink` (when given) returns true
// (it re-opened the link).
PickMotionResult RunPickMotion(RobotDriver& robot, const Eigen::Isometry3d& X_WT, const CellLoopOptions& options,
                               bool suction, const std::function<bool()>& relink = {});

}  // namespace binpick::cell
