#pragma once
// The small interface the cell loop drives a robot through. Poses are X_WT (TCP in world W = robot base), SI
// units. Every call blocks until the robot confirmed the step (or the driver's completion check passed) and
// returns an error otherwise: DeadlineExceeded (no confirmation in time), Unavailable (connection lost),
// Aborted (the robot reported an error), FailedPrecondition (not connected / already failed). After any error
// the driver refuses further motion (the cell must be checked by a person). Not thread-safe: one caller.

#include <chrono>
#include <functional>
#include <string>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace binpick::cell {

// Motion limits of one move.
struct MotionSpeed {
  double linear_m_per_s = 0.25;       // MoveL TCP speed
  double linear_m_per_s2 = 1.2;       // MoveL TCP acceleration
  double joint_rad_per_s = 1.05;      // MoveJ leading-axis speed
  double joint_rad_per_s2 = 1.4;      // MoveJ leading-axis acceleration
};

// What the end effector does.
enum class GripperCommand { kOpen, kClose, kSuctionOn, kSuctionOff };
const char* GripperCommandName(GripperCommand command);

// Whether the end effector holds a part, as far as the robot can tell.
enum class HoldState { kUnknown, kHolding, kEmpty };

struct RobotStatus {
  bool connected = false;
  bool failed = false;          // an error happened; no further motion is accepted
  std::string error;            // what went wrong, when failed
  HoldState hold = HoldState::kUnknown;
  int commands_done = 0;        // confirmed commands since Connect
  int foreign_callbacks_refused = 0;  // UR: confirmation connections from a peer other than the robot, closed
  int stream_bytes_skipped = 0;       // UR: bytes of the controller stream skipped to resynchronise on a package
};

class RobotDriver {
 public:
  virtual ~RobotDriver() = default;
  // Opens the connection (idempotent while connected).
  virtual absl::Status Connect() = 0;
  // Linear move of the TCP to X_WT.
  virtual absl::Status MoveL(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) = 0;
  // Joint move (the robot's own inverse kinematics) to the TCP pose X_WT.
  virtual absl::Status MoveJ(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) = 0;
  // Gripper open/close or suction on/off; returns when the gripper had time to act.
  virtual absl::Status Gripper(GripperCommand command) = 0;
  // Dwell on the robot side.
  virtual absl::Status Wait(std::chrono::milliseconds duration) = 0;
  // After a lost connection (a call answered Unavailable; Status().connected is false): opens it again and clears
  // that failure, so the caller may send the failed command again (every command is an absolute target or an
  // idempotent output: sending it twice does what sending it once does). FailedPrecondition when the driver failed
  // otherwise (a robot error or a missing confirmation: a person must check the cell); Unavailable when the robot
  // cannot be reached; OK when connected. The default (a driver without a link) is Unimplemented.
  virtual absl::Status Reconnect();
  // The pose X_WE of the robot flange E in world W as the robot measures it now (not the last target), for a sensor
  // on the flange (eye-in-hand): the loop asks it right after the move to a scan station was confirmed, with the
  // robot standing still, and sends it with the scan. The default (a driver that cannot read it) is Unimplemented;
  // other errors as for a command (a bad answer fails the driver: no scan is mapped with a pose it cannot vouch for).
  virtual absl::StatusOr<Eigen::Isometry3d> FlangePoseAtCapture();
  virtual RobotStatus Status() const = 0;
  // Short name for logs ("ur", "tcp_line", "simulated").
  virtual std::string Name() const = 0;
};

// The drivers' Reconnect: FailedPrecondition when *status failed while connected (not a lost link); OK when `open`
// and not failed; otherwise clears the failure and returns `connect()`.
absl::Status ReconnectLostLink(RobotStatus* status, bool open, const std::function<absl::Status()>& connect);

}  // namespace binpick::cell
