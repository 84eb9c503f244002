#include "clients/cell/pick_motion.h"

#include <functional>
#include <utility>

namespace binpick::cell {

PickMotionPoses PickPoses(const Eigen::Isometry3d& X_WT, const CellLoopOptions& options) {
  PickMotionPoses poses;
  // Pre-grasp: backed off along the approach axis (TCP +Z) so the last move is straight in.
  poses.X_WT_pre = X_WT * Eigen::Translation3d(0, 0, -options.pre_grasp_offset_m);
  poses.X_WT = X_WT;
  poses.X_WT_retreat = Eigen::Translation3d(0, 0, options.retreat_height_m) * X_WT;
  poses.X_WT_above_place = Eigen::Translation3d(0, 0, options.retreat_height_m) * options.X_W_place;
  poses.X_W_place = options.X_W_place;
  return poses;
}

absl::Status CheckPickMotion(const Eigen::Isometry3d& X_WT, const CellLoopOptions& options) {
  const PickMotionPoses p = PickPoses(X_WT, options);
  const std::pair<const char*, const Eigen::Isometry3d*> moves[] = {{"pre-grasp", &p.X_WT_pre},
                                                                    {"grasp", &p.X_WT},
                                                                    {"retreat", &p.X_WT_retreat},
                                                                    {"above place", &p.X_WT_above_place},
                                                                    {"place", &p.X_W_place}};
  for (const auto& [name, X] : moves) {
    if (absl::Status s = CheckMove(*X, options.workspace, name); !s.ok()) return s;
  }
  return absl::OkStatus();
}

PickMotionResult RunPickMotion(RobotDriver& robot, const Eigen::Isometry3d& X_WT, const CellLoopOptions& options,
                               bool suction, const std::function<bool()>& relink) {
  const PickMotionPoses poses = PickPoses(X_WT, options);
  const Eigen::Isometry3d& X_WT_pre = poses.X_WT_pre;
  const Eigen::Isometry3d& X_WT_retreat = poses.X_WT_retreat;
  const Eigen::Isometry3d& X_WT_above_place = poses.X_WT_above_place;
  PickMotionResult result;
  const auto run = [&](const char* step, const std::function<absl::Status()>& command) {
    if (!result.status.ok()) return;
    result.step = step;
    result.status = command();
    while (absl::IsUnavailable(result.status) && relink && relink()) result.status = command();
  };
  run("move to pre-grasp", [&] { return robot.MoveJ(X_WT_pre, options.approach_speed); });
  run("move to grasp", [&] { return robot.MoveL(X_WT, options.contact_speed); });
  run("gripper close", [&] { return robot.Gripper(suction ? GripperCommand::kSuctionOn : GripperCommand::kClose); });
  run("retreat", [&] { return robot.MoveL(X_WT_retreat, options.approach_speed); });
  result.held_nothing = result.status.ok() && robot.Status().hold == HoldState::kEmpty;
  if (!result.held_nothing) {
    run("move above place", [&] { return robot.MoveJ(X_WT_above_place, options.approach_speed); });
    run("move to place", [&] { return robot.MoveL(options.X_W_place, options.contact_speed); });
  }
  run("gripper open", [&] { return robot.Gripper(suction ? GripperCommand::kSuctionOff : GripperCommand::kOpen); });
  if (!result.held_nothing) run("leave place", [&] { return robot.MoveL(X_WT_above_place, options.approach_speed); });
  return result;
}

}  // namespace binpick::cell
