#pragma once
// Universal Robots driver: sends URScript programs to the controller's secondary interface (TCP port 30002 by
// default). Poses go out as p[x, y, z, rx, ry, rz] in metres and a rotation vector in radians (rotation_conventions.h),
// e.g. `movel(p[0.400000,-0.100000,0.200000,3.141593,0.000000,0.000000], a=1.2, v=0.25)`; the gripper or suction
// is a digital output (`set_digital_out(n, True)`).
//
// The secondary interface does not acknowledge anything, so every command is confirmed by one of two checks:
// - kCallback (default, recommended): the driver listens on callback_bind:callback_port (callback_bind defaults to
//   callback_host: the interface facing the robot, not every interface) and each program ends with
//   `socket_open(callback_host, port, "binpick_ack")` + `socket_send_line("binpick_done <nonce> <seq>", ...)`; the
//   command is done when that exact line arrives from the robot's own address (the peer of the command connection).
//   The nonce is random per driver (per run), so a stale or forged line does not confirm anything; connections from
//   other peers are closed at once (counted in RobotStatus); idle or chatty callback connections are dropped after
//   2 s or 256 bytes without delaying the real confirmation. callback_host must be this PC's address as the robot
//   sees it. A robot that stops (protective stop, runtime error) never sends the line: the command fails with
//   DeadlineExceeded after command_timeout.
// - kTimed: no feedback; the driver waits the estimated duration (trapezoid profile: distance / v + v / a, MoveJ
//   estimated from the TCP path at joint speed * 0.5 m/rad, plus timed_margin). Use only for dry runs: a
//   stopped robot is not noticed.
// In both modes the driver reads what the controller streams on the same connection: a peer close is a dropped
// connection (Unavailable), and a runtime-exception robot message (package type 20, robot message type 10) is
// Aborted with the controller's text. Other state packages are discarded. A byte sequence that is not a package
// header (length 5..64 KiB and a known package type) is skipped byte by byte until the next header
// (resynchronisation; counted in RobotStatus), so a corrupt package cannot hide a runtime exception behind it.
// Robot state packages (type 16) are read for their Cartesian info sub-package (type 4: the actual TCP pose and
// the TCP offset set on the robot): FlangePoseAtCapture waits for the next one after the question (up to 1 s) and
// returns X_WE = X_WT * X_ET^-1 from it; a sub-package with a non-finite value is ignored.
// Not thread-safe.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "clients/cell/move_check.h"
#include "clients/cell/robot_driver.h"
#include "clients/cell/tcp_connection.h"

namespace binpick::cell {

struct UrScriptDriverOptions {
  std::string host = "127.0.0.1";
  int port = 30002;                                      // secondary interface
  std::chrono::milliseconds connect_timeout{3000};  // name resolution included
  AddressResolver resolver;  // name resolution (empty = ::getaddrinfo, bounded by connect_timeout); tests inject one
  enum class Completion { kCallback, kTimed } completion = Completion::kCallback;
  std::string callback_host = "127.0.0.1";               // where the robot connects back to (this PC)
  std::string callback_bind;                             // local listen address ("" = callback_host, never 0.0.0.0
                                                         // unless set so)
  int callback_port = 0;                                 // 0 = any free port (then sent in each program)
  std::chrono::milliseconds command_timeout{30000};      // longest wait for one confirmation
  std::chrono::milliseconds timed_margin{500};           // kTimed: added to every estimate
  int gripper_output = 0;                                // standard digital output driving the gripper
  bool gripper_close_level = true;                       // level that closes the gripper
  int suction_output = 1;                                // digital output switching the vacuum
  double gripper_settle_s = 0.3;                         // dwell after switching an output
  MoveLimits workspace;                                  // every move target must pass CheckMove (move_check.h)
};

class UrScriptDriver : public RobotDriver {
 public:
  explicit UrScriptDriver(UrScriptDriverOptions options);
  absl::Status Connect() override;
  absl::Status MoveL(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) override;
  absl::Status MoveJ(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) override;
  absl::Status Gripper(GripperCommand command) override;
  absl::Status Wait(std::chrono::milliseconds duration) override;
  absl::Status Reconnect() override;
  absl::StatusOr<Eigen::Isometry3d> FlangePoseAtCapture() override;
  RobotStatus Status() const override { return status_; }
  std::string Name() const override { return "ur"; }

  // The URScript pose literal of X_WT: "p[x,y,z,rx,ry,rz]" (metres, rotation vector in radians, 6 decimals).
  static std::string PoseLiteral(const Eigen::Isometry3d& X_WT);

 private:
  // Sends `body` (URScript lines, each indented) as one program and waits for its confirmation.
  absl::Status Run(const std::string& body, std::chrono::milliseconds estimate);
  // Reads the controller's stream; error on a dropped connection or a runtime exception.
  absl::Status Drain(std::chrono::milliseconds wait);
  absl::Status Fail(absl::Status status);
  // The Cartesian info of the robot state package of `length` bytes at the start of stream_ (see the file comment).
  void ReadCartesianInfo(uint32_t length);
  // Waits for "binpick_done <nonce> <seq>" from the robot until the deadline while watching the stream.
  absl::Status AwaitConfirmation(int seq, std::chrono::steady_clock::time_point deadline);
  // Accepts a callback connection arriving before `until` (a peer other than the robot is closed); false when the
  // listener failed.
  bool AcceptCallback(std::chrono::steady_clock::time_point until);
  // Reads every pending callback connection without waiting; true when one sent `expected`.
  bool ConfirmationArrived(const std::string& expected);

  // A callback connection from the robot whose line has not arrived yet.
  struct PendingCallback {
    TcpConnection connection;
    std::string received;
    std::chrono::steady_clock::time_point since;
  };

  UrScriptDriverOptions options_;
  TcpConnection connection_;
  std::unique_ptr<TcpListener> listener_;
  std::string nonce_;                         // per driver (run): in every confirmation line
  std::string robot_address_;                 // peer address of the command connection: the only one that confirms
  std::vector<PendingCallback> pending_callbacks_;
  std::string stream_;            // bytes of the controller's packages not parsed yet
  RobotStatus status_;
  int seq_ = 0;
  bool have_last_ = false;
  Eigen::Isometry3d X_WT_last_ = Eigen::Isometry3d::Identity();  // last commanded pose (kTimed estimates)
  Eigen::Isometry3d X_WE_streamed_ = Eigen::Isometry3d::Identity();  // flange pose of the last Cartesian info
  int cartesian_updates_ = 0;                                       // Cartesian info sub-packages read
};

}  // namespace binpick::cell
