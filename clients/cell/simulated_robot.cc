#include "clients/cell/simulated_robot.h"

#include "absl/strings/str_cat.h"

namespace binpick::cell {

SimulatedRobot::SimulatedRobot(SimulatedRobotOptions options) : options_(std::move(options)) {}

void SimulatedRobot::SetWorld(GraspHook grasp, ReleaseHook release) {
  grasp_ = std::move(grasp);
  release_ = std::move(release);
}

absl::Status SimulatedRobot::Connect() {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  status_.connected = true;
  return absl::OkStatus();
}

absl::Status SimulatedRobot::Begin() {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  if (!status_.connected) return absl::FailedPreconditionError("simulated robot is not connected");
  const int n = static_cast<int>(commands_.size()) + 1;
  if (options_.fault_at_command == n) {
    status_.failed = true;
    status_.error = absl::StrCat("simulated fault at command ", n);
    return absl::AbortedError(status_.error);
  }
  return absl::OkStatus();
}

absl::Status SimulatedRobot::MoveL(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) {
  if (absl::Status s = CheckMove(X_WT, options_.workspace); !s.ok()) return s;
  if (absl::Status s = Begin(); !s.ok()) return s;
  commands_.push_back({RecordedCommand::Kind::kMoveL, X_WT, speed});
  X_WT_ = X_WT;
  ++status_.commands_done;
  return absl::OkStatus();
}

absl::Status SimulatedRobot::MoveJ(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) {
  if (absl::Status s = CheckMove(X_WT, options_.workspace); !s.ok()) return s;
  if (absl::Status s = Begin(); !s.ok()) return s;
  commands_.push_back({RecordedCommand::Kind::kMoveJ, X_WT, speed});
  X_WT_ = X_WT;
  ++status_.commands_done;
  return absl::OkStatus();
}

absl::Status SimulatedRobot::Gripper(GripperCommand command) {
  if (absl::Status s = Begin(); !s.ok()) return s;
  RecordedCommand c{RecordedCommand::Kind::kGripper, X_WT_, MotionSpeed{}};
  c.gripper = command;
  commands_.push_back(c);
  if (command == GripperCommand::kClose || command == GripperCommand::kSuctionOn) {
    ++closes_;
    if (options_.fail_grasps.count(closes_) > 0) {
      status_.hold = HoldState::kEmpty;
    } else {
      status_.hold = (!grasp_ || grasp_(X_WT_)) ? HoldState::kHolding : HoldState::kEmpty;
    }
  } else {
    if (status_.hold == HoldState::kHolding && release_) release_(X_WT_);
    status_.hold = HoldState::kEmpty;
  }
  ++status_.commands_done;
  return absl::OkStatus();
}

absl::Status SimulatedRobot::Wait(std::chrono::milliseconds duration) {
  if (absl::Status s = Begin(); !s.ok()) return s;
  RecordedCommand c{RecordedCommand::Kind::kWait, X_WT_, MotionSpeed{}};
  c.wait = duration;
  commands_.push_back(c);
  ++status_.commands_done;
  return absl::OkStatus();
}

absl::StatusOr<Eigen::Isometry3d> SimulatedRobot::FlangePoseAtCapture() {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  if (!status_.connected) return absl::FailedPreconditionError("simulated robot is not connected");
  return Eigen::Isometry3d(X_WT_ * options_.X_ET.inverse());
}

}  // namespace binpick::cell
