#include "clients/cell/ur_script_driver.h"

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <optional>
#include <random>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "clients/cell/rotation_conventions.h"

namespace binpick::cell {
namespace {

constexpr uint8_t kRobotMessagePackage = 20;
constexpr int8_t kRuntimeExceptionMessage = 10;
constexpr uint32_t kMaxPackageBytes = 64 * 1024;  // real packages are a few KiB
constexpr size_t kMaxCallbackLineBytes = 256;
constexpr std::chrono::milliseconds kCallbackIdleLimit{2000};

uint32_t BigEndian32(const std::string& s, size_t at) {
  return (uint32_t(uint8_t(s[at])) << 24) | (uint32_t(uint8_t(s[at + 1])) << 16) |
         (uint32_t(uint8_t(s[at + 2])) << 8) | uint32_t(uint8_t(s[at + 3]));
}

constexpr uint8_t kRobotStatePackage = 16;
constexpr uint8_t kCartesianInfo = 4;           // robot state sub-package: TCP pose, then the TCP offset
constexpr uint32_t kCartesianInfoBytes = 5 + 12 * 8;
constexpr std::chrono::milliseconds kFreshStateWait{1000};  // the secondary interface streams state at 10 Hz

double BigEndianDouble(const std::string& s, size_t at) {
  const uint64_t bits = (uint64_t(BigEndian32(s, at)) << 32) | uint64_t(BigEndian32(s, at + 4));
  double value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

// p[x, y, z, rx, ry, rz] (metres, rotation vector) at `at` as a pose; nullopt for a non-finite value or a rotation
// vector longer than two turns (not what a controller sends).
std::optional<Eigen::Isometry3d> UrPoseAt(const std::string& s, size_t at) {
  double v[6];
  for (int i = 0; i < 6; ++i) {
    v[i] = BigEndianDouble(s, at + 8 * i);
    if (!std::isfinite(v[i]) || std::abs(v[i]) > 100.0) return std::nullopt;
  }
  if (Eigen::Vector3d(v[3], v[4], v[5]).norm() > 4 * M_PI) return std::nullopt;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  X.linear() = FromUrRotationVector({v[3], v[4], v[5]});
  return X;
}

// Package types of the secondary interface (UR's client interface documentation): modbus info 5, robot state 16,
// robot message 20, HMC message 22, safety setup 23, safety compliance tolerances 24, program state 25.
bool PlausiblePackageHeader(uint32_t length, uint8_t type) {
  constexpr uint8_t kKnownTypes[] = {5, 16, 20, 22, 23, 24, 25};
  return length >= 5 && length <= kMaxPackageBytes &&
         std::find(std::begin(kKnownTypes), std::end(kKnownTypes), type) != std::end(kKnownTypes);
}

// A per-run random confirmation nonce (64 bits, hex): a forged or stale "binpick_done" line cannot guess it.
std::string RandomNonce() {
  std::random_device device;
  const uint64_t value = (uint64_t(device()) << 32) ^ uint64_t(device());
  return absl::StrFormat("%016x", value);
}

// Time of a trapezoid profile over `distance` at speed v and acceleration a.
double ProfileSeconds(double distance, double v, double a) {
  if (distance <= 0 || v <= 0 || a <= 0) return 0;
  const double d_ramp = v * v / a;  // accelerate + decelerate
  if (distance < d_ramp) return 2.0 * std::sqrt(distance / a);
  return distance / v + v / a;
}

}  // namespace

UrScriptDriver::UrScriptDriver(UrScriptDriverOptions options) : options_(std::move(options)), nonce_(RandomNonce()) {}

std::string UrScriptDriver::PoseLiteral(const Eigen::Isometry3d& X_WT) {
  const UrRotationVector r = ToUrRotationVector(X_WT.linear());
  const Eigen::Vector3d p = X_WT.translation();
  return absl::StrFormat("p[%.6f,%.6f,%.6f,%.6f,%.6f,%.6f]", p.x(), p.y(), p.z(), r.rx, r.ry, r.rz);
}

absl::Status UrScriptDriver::Fail(absl::Status status) {
  status_.failed = true;
  status_.error = status.ToString();
  if (absl::IsUnavailable(status)) {
    status_.connected = false;
    connection_.Close();
  }
  return status;
}

absl::Status UrScriptDriver::Connect() {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  if (connection_.is_open()) return absl::OkStatus();
  absl::StatusOr<TcpConnection> c = TcpConnection::Connect(options_.host, options_.port, options_.connect_timeout,
                                                          options_.resolver);
  if (!c.ok()) return c.status();
  connection_ = std::move(*c);
  robot_address_ = connection_.PeerAddress();
  if (options_.completion == UrScriptDriverOptions::Completion::kCallback && listener_ == nullptr) {
    const std::string bind = options_.callback_bind.empty() ? options_.callback_host : options_.callback_bind;
    absl::StatusOr<std::unique_ptr<TcpListener>> l = TcpListener::Listen(bind, options_.callback_port);
    if (!l.ok()) return l.status();
    listener_ = std::move(*l);
  }
  status_.connected = true;
  return absl::OkStatus();
}

absl::Status UrScriptDriver::Reconnect() {
  return ReconnectLostLink(&status_, connection_.is_open(), [this] {
    connection_.Close();
    stream_.clear();
    pending_callbacks_.clear();
    return Connect();  // the listener, its port and the run's nonce stay
  });
}

absl::Status UrScriptDriver::Drain(std::chrono::milliseconds wait) {
  absl::Status s = connection_.ReadAvailable(wait, &stream_);
  if (absl::IsResourceExhausted(s)) return absl::AbortedError("UR controller " + options_.host + ": " + s.ToString());
  if (!s.ok()) return absl::UnavailableError("UR controller " + options_.host + " closed the connection (" +
                                            std::string(s.message()) + ")");
  // Packages: int32 length (big-endian, including these 5 bytes), uint8 type, payload.
  while (stream_.size() >= 5) {
    const uint32_t length = BigEndian32(stream_, 0);
    if (!PlausiblePackageHeader(length, uint8_t(stream_[4]))) {
      // Not the start of a package (a corrupt or cut one): step one byte and look for the next header, so a
      // runtime exception that follows is still seen.
      stream_.erase(0, 1);
      ++status_.stream_bytes_skipped;
      continue;
    }
    if (stream_.size() < length) break;
    const uint8_t type = uint8_t(stream_[4]);
    // Robot message: uint64 timestamp, int8 source, int8 robot message type; runtime exception: int32 line,
    // int32 column, text.
    if (type == kRobotMessagePackage && length >= 5 + 8 + 2 + 8 && int8_t(stream_[14]) == kRuntimeExceptionMessage) {
      const int line = static_cast<int32_t>(BigEndian32(stream_, 15));
      const int column = static_cast<int32_t>(BigEndian32(stream_, 19));
      const std::string text = stream_.substr(23, length - 23);
      stream_.erase(0, length);
      return absl::AbortedError(absl::StrCat("UR runtime exception at script line ", line, ":", column, ": ", text));
    }
    if (type == kRobotStatePackage) ReadCartesianInfo(length);
    stream_.erase(0, length);
  }
  return absl::OkStatus();
}

void UrScriptDriver::ReadCartesianInfo(uint32_t length) {
  // Sub-packages: int32 length (including these 5 bytes), uint8 type, payload; Cartesian info = the TCP pose
  // p[x..rz] (actual, base frame) and the TCP offset p[x..rz] (TCP in the flange), 12 big-endian doubles.
  for (size_t at = 5; at + 5 <= length;) {
    const uint32_t sub = BigEndian32(stream_, at);
    if (sub < 5 || at + sub > length) return;  // a cut state package: keep the last good pose
    if (uint8_t(stream_[at + 4]) == kCartesianInfo && sub >= kCartesianInfoBytes) {
      const std::optional<Eigen::Isometry3d> X_WT = UrPoseAt(stream_, at + 5);
      const std::optional<Eigen::Isometry3d> X_ET = UrPoseAt(stream_, at + 5 + 48);
      if (X_WT && X_ET) {
        X_WE_streamed_ = *X_WT * X_ET->inverse();
        ++cartesian_updates_;
      }
    }
    at += sub;
  }
}

absl::StatusOr<Eigen::Isometry3d> UrScriptDriver::FlangePoseAtCapture() {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  if (!connection_.is_open()) return absl::FailedPreconditionError("UR driver is not connected");
  // A state package that arrives after the question: the robot has stood still since its last move was confirmed.
  const int before = cartesian_updates_;
  const auto deadline = std::chrono::steady_clock::now() + kFreshStateWait;
  while (cartesian_updates_ == before) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return Fail(absl::DeadlineExceededError(absl::StrCat(
          "UR controller ", options_.host, " streamed no Cartesian info (robot state) within ",
          kFreshStateWait.count(), " ms: no flange pose for the scan")));
    }
    if (absl::Status s = Drain(std::chrono::milliseconds(20)); !s.ok()) return Fail(s);
  }
  return X_WE_streamed_;
}

absl::Status UrScriptDriver::Run(const std::string& body, std::chrono::milliseconds estimate) {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  if (!connection_.is_open()) return absl::FailedPreconditionError("UR driver is not connected");
  if (absl::Status s = Drain(std::chrono::milliseconds(0)); !s.ok()) return Fail(s);
  const int seq = ++seq_;
  const bool callback = options_.completion == UrScriptDriverOptions::Completion::kCallback;
  std::string program = absl::StrCat("def binpick_cmd_", seq, "():\n", body);
  if (callback) {
    absl::StrAppend(&program, "  socket_open(\"", options_.callback_host, "\", ", listener_->port(),
                    ", \"binpick_ack\")\n", "  socket_send_line(\"binpick_done ", nonce_, " ", seq,
                    "\", \"binpick_ack\")\n",
                    "  socket_close(\"binpick_ack\")\n");
  }
  absl::StrAppend(&program, "end\n");
  if (absl::Status s = connection_.SendAll(program); !s.ok()) {
    return Fail(absl::UnavailableError("UR controller " + options_.host + ": " + std::string(s.message())));
  }
  const auto start = std::chrono::steady_clock::now();
  if (!callback) {
    const auto until = start + estimate + options_.timed_margin;
    while (std::chrono::steady_clock::now() < until) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (absl::Status s = Drain(std::min(left, std::chrono::milliseconds(20))); !s.ok()) return Fail(s);
    }
    ++status_.commands_done;
    return absl::OkStatus();
  }
  return AwaitConfirmation(seq, start + options_.command_timeout);
}

bool UrScriptDriver::AcceptCallback(std::chrono::steady_clock::time_point until) {
  absl::StatusOr<TcpConnection> accepted = listener_->Accept(until);
  if (!accepted.ok()) return absl::IsDeadlineExceeded(accepted.status());
  if (accepted->PeerAddress() != robot_address_) {  // only the robot may confirm
    ++status_.foreign_callbacks_refused;
    return true;
  }
  pending_callbacks_.push_back({std::move(*accepted), "", std::chrono::steady_clock::now()});
  return true;
}

bool UrScriptDriver::ConfirmationArrived(const std::string& expected) {
  const auto now = std::chrono::steady_clock::now();
  bool confirmed = false;
  for (auto it = pending_callbacks_.begin(); it != pending_callbacks_.end();) {
    const absl::Status read = it->connection.ReadAvailable(std::chrono::milliseconds(0), &it->received);
    const size_t nl = it->received.find('\n');
    std::string line = it->received.substr(0, nl);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const bool complete = nl != std::string::npos;
    confirmed = confirmed || (complete && line == expected);
    // A line is answered once; a connection that sends too much, closes early or idles too long is dropped,
    // without delaying the others.
    const bool drop = complete || !read.ok() || it->received.size() > kMaxCallbackLineBytes ||
                      now - it->since > kCallbackIdleLimit;
    it = drop ? pending_callbacks_.erase(it) : std::next(it);
  }
  return confirmed;
}

absl::Status UrScriptDriver::AwaitConfirmation(int seq, std::chrono::steady_clock::time_point deadline) {
  const std::string expected = absl::StrCat("binpick_done ", nonce_, " ", seq);
  while (true) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      pending_callbacks_.clear();
      return Fail(absl::DeadlineExceededError(absl::StrCat(
          "UR command ", seq, " not confirmed within ", options_.command_timeout.count(),
          " ms (robot stopped, program not started, or it cannot reach ", options_.callback_host, ":",
          listener_->port(), ")")));
    }
    if (!AcceptCallback(std::min(deadline, now + std::chrono::milliseconds(10)))) {
      return Fail(absl::UnavailableError("UR callback listener failed"));
    }
    if (ConfirmationArrived(expected)) {
      pending_callbacks_.clear();
      ++status_.commands_done;
      return absl::OkStatus();
    }
    if (absl::Status s = Drain(std::chrono::milliseconds(0)); !s.ok()) return Fail(s);
  }
}

absl::Status UrScriptDriver::MoveL(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) {
  if (absl::Status s = CheckMove(X_WT, options_.workspace); !s.ok()) return s;
  const double d = have_last_ ? (X_WT.translation() - X_WT_last_.translation()).norm() : 0.0;
  const auto estimate = std::chrono::milliseconds(
      static_cast<int64_t>(1e3 * ProfileSeconds(d, speed.linear_m_per_s, speed.linear_m_per_s2)));
  absl::Status s = Run(absl::StrFormat("  movel(%s, a=%.4f, v=%.4f)\n", PoseLiteral(X_WT), speed.linear_m_per_s2,
                                       speed.linear_m_per_s),
                       estimate);
  if (s.ok()) {
    X_WT_last_ = X_WT;
    have_last_ = true;
  }
  return s;
}

absl::Status UrScriptDriver::MoveJ(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) {
  if (absl::Status s = CheckMove(X_WT, options_.workspace); !s.ok()) return s;
  // Estimate: the TCP path at 0.5 m per radian of the leading axis, or a full second when nothing is known.
  const double d = have_last_ ? (X_WT.translation() - X_WT_last_.translation()).norm() : 0.5;
  const double angle_rad = d / 0.5;
  const auto estimate = std::chrono::milliseconds(
      static_cast<int64_t>(1e3 * ProfileSeconds(angle_rad, speed.joint_rad_per_s, speed.joint_rad_per_s2)));
  absl::Status s = Run(absl::StrFormat("  movej(%s, a=%.4f, v=%.4f)\n", PoseLiteral(X_WT), speed.joint_rad_per_s2,
                                       speed.joint_rad_per_s),
                       estimate);
  if (s.ok()) {
    X_WT_last_ = X_WT;
    have_last_ = true;
  }
  return s;
}

absl::Status UrScriptDriver::Gripper(GripperCommand command) {
  const bool suction = command == GripperCommand::kSuctionOn || command == GripperCommand::kSuctionOff;
  const int output = suction ? options_.suction_output : options_.gripper_output;
  bool level = true;
  switch (command) {
    case GripperCommand::kClose: level = options_.gripper_close_level; break;
    case GripperCommand::kOpen: level = !options_.gripper_close_level; break;
    case GripperCommand::kSuctionOn: level = true; break;
    case GripperCommand::kSuctionOff: level = false; break;
  }
  const std::string body = absl::StrFormat("  set_digital_out(%d, %s)\n  sleep(%.3f)\n", output,
                                           level ? "True" : "False", options_.gripper_settle_s);
  return Run(body, std::chrono::milliseconds(static_cast<int64_t>(1e3 * options_.gripper_settle_s)));
}

absl::Status UrScriptDriver::Wait(std::chrono::milliseconds duration) {
  return Run(absl::StrFormat("  sleep(%.3f)\n", duration.count() / 1e3), duration);
}

}  // namespace binpick::cell
