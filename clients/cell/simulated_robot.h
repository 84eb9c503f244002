#pragma once
// An in-process robot for simulation and tests: every command succeeds at once (no motion time) and is recorded.
// A world hook (e.g. the synthetic belt) decides whether closing the gripper at the current TCP pose takes a part;
// the robot can be told to miss given grasps (gripper closes on nothing) or to fault at a given command. Not
// thread-safe.

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "clients/cell/move_check.h"
#include "clients/cell/robot_driver.h"

namespace binpick::cell {

struct SimulatedRobotOptions {
  std::set<int> fail_grasps;    // 1-based numbers of gripper closes that take nothing (the part stays put)
  int fault_at_command = 0;     // 1-based command number that fails with Aborted ("simulated fault"); 0 = never
  MoveLimits workspace;         // every move target must pass CheckMove (move_check.h); refused ones are not recorded
  // The TCP T in the flange E: FlangePoseAtCapture() is the exact X_WE = X_WT * X_ET^-1 of the last move target.
  Eigen::Isometry3d X_ET = Eigen::Isometry3d::Identity();
};

// One recorded command.
struct RecordedCommand {
  enum class Kind { kMoveL, kMoveJ, kGripper, kWait } kind;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  // moves: the target; others: the TCP pose at the time
  MotionSpeed speed;
  GripperCommand gripper = GripperCommand::kOpen;
  std::chrono::milliseconds wait{0};
};

class SimulatedRobot : public RobotDriver {
 public:
  // Returns true when closing the gripper with the TCP at X_WT takes a part.
  using GraspHook = std::function<bool(const Eigen::Isometry3d& X_WT)>;
  // Called when the gripper opens while holding a part, TCP at X_WT.
  using ReleaseHook = std::function<void(const Eigen::Isometry3d& X_WT)>;

  explicit SimulatedRobot(SimulatedRobotOptions options = {});
  // Without a grasp hook every close (that is not told to fail) holds a part.
  void SetWorld(GraspHook grasp, ReleaseHook release);

  absl::Status Connect() override;
  absl::Status MoveL(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) override;
  absl::Status MoveJ(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) override;
  absl::Status Gripper(GripperCommand command) override;
  absl::Status Wait(std::chrono::milliseconds duration) override;
  absl::StatusOr<Eigen::Isometry3d> FlangePoseAtCapture() override;
  RobotStatus Status() const override { return status_; }
  std::string Name() const override { return "simulated"; }

  const std::vector<RecordedCommand>& commands() const { return commands_; }
  const Eigen::Isometry3d& X_WT() const { return X_WT_; }

 private:
  absl::Status Begin();

  SimulatedRobotOptions options_;
  GraspHook grasp_;
  ReleaseHook release_;
  RobotStatus status_;
  std::vector<RecordedCommand> commands_;
  Eigen::Isometry3d X_WT_ = Eigen::Isometry3d::Identity();
  int closes_ = 0;
};

}  // namespace binpick::cell
