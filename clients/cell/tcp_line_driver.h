#pragma once
// Text-frame driver for PLCs and robots that take poses as lines over TCP (the seed's Mitsubishi arm: the PC sends
// coordinates and angle, the arm moves, turns the gripper and picks). Each command is one frame built from a
// template; the robot answers one line per frame: "OK" (optionally "OK HOLDING" / "OK EMPTY" after a gripper
// close, when it can sense the part) or "ERR <text>". No answer within ack_timeout is DeadlineExceeded; a closed
// connection is Unavailable; "ERR ..." or anything unexpected is Aborted. After an error no further frames are sent.
// A move whose target fails CheckMove (options.workspace) is InvalidArgument and nothing is sent.
//
// Templates: literal text with {name} or {name:FMT} fields, FMT a printf-style precision for numbers (".2f",
// ".0f", "d"; [flags "+- 0"][width][.precision] then f, d, e or g, width and precision of at most 2 digits);
// "{{" and "}}" are literal braces. Fields:
//   move frames:    x_mm y_mm z_mm x_m y_m z_m, the rotation of the configured convention (a_deg b_deg c_deg for
//                   kuka / fanuc (= w, p, r) / mitsubishi; also w_deg p_deg r_deg; rx ry rz for ur; q1..q4 for abb),
//                   speed_mm_s, speed_pct (of max_speed_mm_s), seq
//   gripper frames: gripper (the configured word for open/close/suction on/off), seq
//   wait frames:    ms, seq
//   pose query:     seq (FlangePoseAtCapture, eye-in-hand cells: the robot answers
//                   "<pose_reply> x_mm,y_mm,z_mm,<rotation of the convention>", its flange pose X_WE, parsed strictly
//                   by line_pose_reply.h; "ERR <text>" is Aborted, a reply that does not parse is Aborted and fails
//                   the driver)
// Not thread-safe.

#include <chrono>
#include <map>
#include <string>

#include "absl/status/statusor.h"
#include "clients/cell/move_check.h"
#include "clients/cell/robot_driver.h"
#include "clients/cell/rotation_conventions.h"
#include "clients/cell/tcp_connection.h"

namespace binpick::cell {

struct TcpLineDriverOptions {
  std::string host = "127.0.0.1";
  int port = 10001;
  std::chrono::milliseconds connect_timeout{3000};  // name resolution included
  AddressResolver resolver;  // name resolution (empty = ::getaddrinfo, bounded by connect_timeout); tests inject one
  std::chrono::milliseconds ack_timeout{10000};   // longest wait for the answer to one frame (includes the motion)
  RotationConvention convention = RotationConvention::kMitsubishiAbc;
  std::string move_l_frame = "{x_mm:.2f},{y_mm:.2f},{z_mm:.2f},{a_deg:.2f},{b_deg:.2f},{c_deg:.2f}\n";
  std::string move_j_frame = "{x_mm:.2f},{y_mm:.2f},{z_mm:.2f},{a_deg:.2f},{b_deg:.2f},{c_deg:.2f}\n";
  std::string gripper_frame = "GRIP,{gripper}\n";
  std::string wait_frame = "WAIT,{ms}\n";
  std::string pose_query_frame = "POSE?\n";
  std::string pose_reply = "POSE";
  std::string open_word = "OPEN", close_word = "CLOSE", suction_on_word = "ON", suction_off_word = "OFF";
  std::string ok_reply = "OK";
  std::string error_prefix = "ERR";
  double max_speed_mm_s = 1000.0;                 // 100 % for speed_pct
  MoveLimits workspace;                           // every move target must pass CheckMove (move_check.h)
};

class TcpLineDriver : public RobotDriver {
 public:
  explicit TcpLineDriver(TcpLineDriverOptions options);
  // Also checks every template (InvalidArgument naming the unknown field).
  absl::Status Connect() override;
  absl::Status MoveL(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) override;
  absl::Status MoveJ(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) override;
  absl::Status Gripper(GripperCommand command) override;
  absl::Status Wait(std::chrono::milliseconds duration) override;
  absl::Status Reconnect() override;
  absl::StatusOr<Eigen::Isometry3d> FlangePoseAtCapture() override;
  RobotStatus Status() const override { return status_; }
  std::string Name() const override { return "tcp_line"; }

  // Fills a template (syntax above). InvalidArgument for unknown fields, bad formats, unbalanced braces, a number
  // that is NaN or infinite (never printed) or one whose text would not fit 63 characters (never cut).
  static absl::StatusOr<std::string> FormatFrame(const std::string& templ, const std::map<std::string, double>& numbers,
                                                 const std::map<std::string, std::string>& words);
  // The numeric fields of a move frame for X_WT in `convention`.
  static std::map<std::string, double> PoseFields(const Eigen::Isometry3d& X_WT, RotationConvention convention);

 private:
  absl::Status Move(const std::string& templ, const Eigen::Isometry3d& X_WT, const MotionSpeed& speed);
  // Sends one frame and waits for its answer; *reply_rest gets what follows "OK".
  absl::Status Exchange(const std::string& frame, std::string* reply_rest);
  // Sends one frame and returns the answer line, stripped ("ERR ..." already Aborted); `shown` gets the frame as
  // logged.
  absl::StatusOr<std::string> SendAndReadLine(const std::string& frame, std::string* shown);
  absl::Status Fail(absl::Status status);

  TcpLineDriverOptions options_;
  TcpConnection connection_;
  RobotStatus status_;
  int seq_ = 0;
};

}  // namespace binpick::cell
