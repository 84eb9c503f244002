#include "clients/cell/robot_driver.h"

#include <string>

namespace binpick::cell {

const char* GripperCommandName(GripperCommand command) {
  switch (command) {
    case GripperCommand::kOpen: return "open";
    case GripperCommand::kClose: return "close";
    case GripperCommand::kSuctionOn: return "suction_on";
    case GripperCommand::kSuctionOff: return "suction_off";
  }
  return "?";
}

absl::Status RobotDriver::Reconnect() {
  return absl::UnimplementedError("the " + Name() + " driver has no connection to re-open");
}

absl::StatusOr<Eigen::Isometry3d> RobotDriver::FlangePoseAtCapture() {
  return absl::UnimplementedError("the " + Name() + " driver cannot read the robot's flange pose (eye-in-hand needs it)");
}

absl::Status ReconnectLostLink(RobotStatus* status, bool open, const std::function<absl::Status()>& connect) {
  if (status->failed && status->connected) {
    return absl::FailedPreconditionError("not a lost connection, the robot driver failed: " + status->error);
  }
  if (open && !status->failed) return absl::OkStatus();
  status->failed = false;
  status->error.clear();
  return connect();
}

}  // namespace binpick::cell
