#pragma once
// Test doubles of real robots on loopback, each on its own thread, that PARSE what the drivers send:
// - FakeUrController: the UR secondary interface. Reads URScript programs (def ... end), parses movel/movej pose
//   literals, set_digital_out and the completion callback (socket_open host/port + socket_send_line text), and
//   answers like a controller would: connects back with the line, or stays silent, drops the connection, or
//   streams a runtime-exception robot message.
// - FakeLineRobot: a PLC/robot that reads one text frame a line, splits it at commas and answers "OK", "ERR ..",
//   nothing, or closes the connection; a "POSE?" query gets the pose reply line it was given (SetPoseReply).

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <limits>
#include <functional>
#include <set>
#include <mutex>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include <Eigen/Geometry>
#include <vector>

#include "absl/strings/str_split.h"
#include "clients/cell/rotation_conventions.h"
#include "clients/cell/tcp_connection.h"
#include "clients/cell/tcp_line_driver.h"

namespace binpick::cell::testing {

// X_WT of a TCP pointing down (180 deg about X), turned by yaw about world Z, at (x, y, z) metres.
inline Eigen::Isometry3d DownPose(double x, double y, double z, double yaw_rad) {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
  X_WT.translation() = Eigen::Vector3d(x, y, z);
  return X_WT;
}

struct ParsedUrCommand {
  std::string kind;            // movel, movej, set_digital_out, sleep
  std::vector<double> pose;    // x y z rx ry rz (moves)
  double a = 0, v = 0;         // moves
  int output = -1;             // set_digital_out
  bool level = false;
};

class FakeUrController {
 public:
  // kGarbageThenRuntimeErrorAt: at program `at`, a corrupt package start, then the runtime exception, in one write.
  enum class Behaviour { kAck, kSilentFrom, kDropAt, kRuntimeErrorAt, kGarbageThenRuntimeErrorAt };
  // `at` = 1-based program number where the behaviour starts (kAck ignores it).
  explicit FakeUrController(Behaviour behaviour = Behaviour::kAck, int at = 0) : behaviour_(behaviour), at_(at) {
    listener_ = std::move(*TcpListener::Listen("127.0.0.1", 0));
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakeUrController() {
    stop_ = true;
    thread_.join();
  }
  int port() const { return listener_->port(); }
  std::vector<ParsedUrCommand> commands() {
    std::lock_guard<std::mutex> lock(mu_);
    return commands_;
  }
  std::vector<std::string> programs() {
    std::lock_guard<std::mutex> lock(mu_);
    return programs_;
  }
  // From now on, stream a robot state package (type 16) with a Cartesian info sub-package (type 4: the TCP pose
  // X_WT and the TCP offset X_ET, each p[x, y, z, rx, ry, rz] as big-endian doubles) every 50 ms, as a controller
  // streams its state; ``nan_at` >= 0 replaces that double (0..11) by NaN (a corrupt package).
  void StreamCartesianInfo(const Eigen::Isometry3d& X_WT, const Eigen::Isometry3d& X_ET, int nan_at = -1) {
    std::string sub;
    const auto put32 = [](std::string* out, uint32_t v) {
      for (int s = 24; s >= 0; s -= 8) *out += char((v >> s) & 0xff);
    };
    put32(&sub, 5 + 12 * 8);
    sub += char(4);
    int k = 0;
    for (const Eigen::Isometry3d* X : {&X_WT, &X_ET}) {
      const UrRotationVector r = ToUrRotationVector(X->linear());
      for (double v : {X->translation().x(), X->translation().y(), X->translation().z(), r.rx, r.ry, r.rz}) {
        if (k++ == nan_at) v = std::numeric_limits<double>::quiet_NaN();
        uint64_t bits;
        std::memcpy(&bits, &v, 8);
        for (int s = 56; s >= 0; s -= 8) sub += char((bits >> s) & 0xff);
      }
    }
    // A robot-mode sub-package (type 0) first, as real state packages start with it.
    std::string mode;
    put32(&mode, 5 + 4);
    mode += char(0);
    mode += std::string(4, '\0');
    std::string pkg;
    put32(&pkg, 5 + mode.size() + sub.size());
    pkg += char(16);
    pkg += mode + sub;
    std::lock_guard<std::mutex> lock(mu_);
    state_package_ = pkg;
  }

 private:
  void Serve() {
    const auto far = [] { return std::chrono::steady_clock::now() + std::chrono::milliseconds(50); };
    absl::StatusOr<TcpConnection> c;
    while (!stop_) {
      c = listener_->Accept(far());
      if (c.ok()) break;
    }
    if (!c.ok()) return;
    std::string program;
    int n = 0;
    while (!stop_) {
      absl::StatusOr<std::string> line = c->ReadLine(far());
      if (absl::IsDeadlineExceeded(line.status())) {
        std::lock_guard<std::mutex> lock(mu_);
        if (!state_package_.empty()) (void)c->SendAll(state_package_);
        continue;
      }
      if (!line.ok()) return;
      program += *line + "\n";
      if (*line != "end") continue;
      ++n;
      Parse(program);
      const std::string text = program;
      program.clear();
      if (behaviour_ == Behaviour::kDropAt && n == at_) {
        c->Close();
        return;
      }
      if (behaviour_ == Behaviour::kSilentFrom && n >= at_) continue;
      const bool garbage = behaviour_ == Behaviour::kGarbageThenRuntimeErrorAt && n == at_;
      if ((behaviour_ == Behaviour::kRuntimeErrorAt && n == at_) || garbage) {
        // Robot message package: int32 length, uint8 type 20, uint64 timestamp, int8 source, int8 type 10
        // (runtime exception), int32 line, int32 column, text.
        const std::string msg = "movel: Inverse kinematics failed";
        std::string pkg;
        const uint32_t length = 5 + 8 + 2 + 8 + msg.size();
        for (int s = 24; s >= 0; s -= 8) pkg += char((length >> s) & 0xff);
        pkg += char(20);
        pkg += std::string(8, '\0');
        pkg += char(-2);
        pkg += char(10);
        pkg += std::string("\0\0\0\2\0\0\0\3", 8);
        pkg += msg;
        // A package cut short by a controller hiccup: a length that claims 2 GiB, then junk.
        if (garbage) pkg.insert(0, std::string("\x7f\xff\xff\xff\x10junk\x00\x03", 11));
        (void)c->SendAll(pkg);
        continue;
      }
      // Also stream an unrelated state package first, like a real controller does.
      (void)c->SendAll(std::string("\0\0\0\x0a\x10\1\2\3\4\5", 10));
      std::smatch m;
      static const std::regex open_re("socket_open\\(\"([^\"]+)\", (\\d+), \"binpick_ack\"\\)");
      static const std::regex send_re("socket_send_line\\(\"([^\"]+)\", \"binpick_ack\"\\)");
      std::smatch s;
      if (std::regex_search(text, m, open_re) && std::regex_search(text, s, send_re)) {
        absl::StatusOr<TcpConnection> back =
            TcpConnection::Connect(m[1].str(), std::stoi(m[2].str()), std::chrono::seconds(2));
        if (back.ok()) (void)back->SendAll(s[1].str() + "\n");
      }
    }
  }

  void Parse(const std::string& program) {
    std::lock_guard<std::mutex> lock(mu_);
    programs_.push_back(program);
    static const std::regex move_re("(movel|movej)\\(p\\[([^\\]]*)\\], a=([0-9.eE+-]+), v=([0-9.eE+-]+)\\)");
    static const std::regex out_re("set_digital_out\\((\\d+), (True|False)\\)");
    std::istringstream lines(program);
    std::string line;
    while (std::getline(lines, line)) {
      std::smatch m;
      if (std::regex_search(line, m, move_re)) {
        ParsedUrCommand c;
        c.kind = m[1].str();
        for (absl::string_view f : absl::StrSplit(m[2].str(), ',')) c.pose.push_back(std::stod(std::string(f)));
        c.a = std::stod(m[3].str());
        c.v = std::stod(m[4].str());
        commands_.push_back(c);
      } else if (std::regex_search(line, m, out_re)) {
        ParsedUrCommand c;
        c.kind = "set_digital_out";
        c.output = std::stoi(m[1].str());
        c.level = m[2].str() == "True";
        commands_.push_back(c);
      }
    }
  }

  Behaviour behaviour_;
  int at_;
  std::unique_ptr<TcpListener> listener_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::vector<ParsedUrCommand> commands_;
  std::vector<std::string> programs_;
  std::string state_package_;
};

// The TCP-line driver's options for a FakeLineRobot on 127.0.0.1:`port`, with a short answer timeout (800 ms).
inline TcpLineDriverOptions LineDriverOptions(int port) {
  TcpLineDriverOptions o;
  o.port = port;
  o.ack_timeout = std::chrono::milliseconds(800);
  return o;
}

class FakeLineRobot {
 public:
  enum class Behaviour { kOk, kErrorAt, kSilentAt, kDropAt };
  // `at` = 1-based frame number where the behaviour happens. `hold_reply`: answer to gripper closes
  // ("OK HOLDING" when true).
  explicit FakeLineRobot(Behaviour behaviour = Behaviour::kOk, int at = 0, bool hold_reply = false)
      : behaviour_(behaviour), at_(at), hold_reply_(hold_reply) {
    listener_ = std::move(*TcpListener::Listen("127.0.0.1", 0));
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakeLineRobot() {
    stop_ = true;
    thread_.join();
  }
  int port() const { return listener_->port(); }
  // Each received frame split at commas.
  std::vector<std::vector<std::string>> frames() {
    std::lock_guard<std::mutex> lock(mu_);
    return frames_;
  }
  // The whole line answered to "POSE?" (without the line end); the default "ERR no pose" is a robot refusing.
  void SetPoseReply(std::string line) {
    std::lock_guard<std::mutex> lock(mu_);
    pose_reply_ = std::move(line);
  }

 private:
  void Serve() {
    const auto soon = [] { return std::chrono::steady_clock::now() + std::chrono::milliseconds(50); };
    absl::StatusOr<TcpConnection> c;
    while (!stop_) {
      c = listener_->Accept(soon());
      if (c.ok()) break;
    }
    if (!c.ok()) return;
    int n = 0;
    while (!stop_) {
      absl::StatusOr<std::string> line = c->ReadLine(soon());
      if (absl::IsDeadlineExceeded(line.status())) continue;
      if (!line.ok()) return;
      ++n;
      std::vector<std::string> fields = absl::StrSplit(*line, ',');
      {
        std::lock_guard<std::mutex> lock(mu_);
        frames_.push_back(fields);
      }
      if (n == at_ && behaviour_ == Behaviour::kDropAt) {
        c->Close();
        return;
      }
      if (n == at_ && behaviour_ == Behaviour::kSilentAt) continue;
      if (n == at_ && behaviour_ == Behaviour::kErrorAt) {
        (void)c->SendAll("ERR position out of reach\n");
        continue;
      }
      if (*line == "POSE?") {
        std::lock_guard<std::mutex> lock(mu_);
        (void)c->SendAll(pose_reply_ + "\n");
        continue;
      }
      const bool close = fields.size() == 2 && fields[0] == "GRIP" && fields[1] == "CLOSE";
      (void)c->SendAll(close && hold_reply_ ? "OK HOLDING\n" : "OK\n");
    }
  }

  Behaviour behaviour_;
  int at_;
  bool hold_reply_;
  std::unique_ptr<TcpListener> listener_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::vector<std::vector<std::string>> frames_;
  std::string pose_reply_ = "ERR no pose";
};

// A line robot (the TCP-line driver's default Mitsubishi frames) that acts on a world: move frames set its TCP pose
// (parsed back from x, y, z mm and A, B, C deg), "GRIP,CLOSE" calls `grasp` at that pose once (answering
// "OK HOLDING" / "OK EMPTY"; closing again while holding keeps the part), "GRIP,OPEN" while holding calls
// `release`. At the frame numbers in `drop_after` it executes the frame and then drops the connection without
// answering; at those in `drop_before` it drops it without executing. It accepts the next connection after a drop.
class WorldLineRobot {
 public:
  using GraspHook = std::function<bool(const Eigen::Isometry3d& X_WT)>;
  using ReleaseHook = std::function<void(const Eigen::Isometry3d& X_WT)>;
  WorldLineRobot(GraspHook grasp, ReleaseHook release, std::set<int> drop_after, std::set<int> drop_before)
      : grasp_(std::move(grasp)), release_(std::move(release)), drop_after_(std::move(drop_after)),
        drop_before_(std::move(drop_before)) {
    listener_ = std::move(*TcpListener::Listen("127.0.0.1", 0));
    thread_ = std::thread([this] { Serve(); });
  }
  ~WorldLineRobot() {
    stop_ = true;
    thread_.join();
  }
  int port() const { return listener_->port(); }
  int connections() const { return connections_; }
  int grasps_taken() const { return grasps_taken_; }

 private:
  void Serve() {
    const auto soon = [] { return std::chrono::steady_clock::now() + std::chrono::milliseconds(50); };
    int n = 0;
    while (!stop_) {
      absl::StatusOr<TcpConnection> c = listener_->Accept(soon());
      if (!c.ok()) continue;
      ++connections_;
      while (!stop_) {
        absl::StatusOr<std::string> line = c->ReadLine(soon());
        if (absl::IsDeadlineExceeded(line.status())) continue;
        if (!line.ok()) break;
        ++n;
        if (drop_before_.count(n) > 0) break;
        const std::string reply = Execute(absl::StrSplit(*line, ','));
        if (drop_after_.count(n) > 0) break;
        (void)c->SendAll(reply + "\n");
      }
    }
  }

  std::string Execute(const std::vector<std::string>& f) {
    if (f.size() == 2 && f[0] == "GRIP") {
      if (f[1] == "CLOSE") {
        if (!holding_) holding_ = grasp_(X_WT_);
        grasps_taken_ += holding_ ? 1 : 0;
        return holding_ ? "OK HOLDING" : "OK EMPTY";
      }
      if (holding_) release_(X_WT_);
      holding_ = false;
      return "OK";
    }
    if (f.size() != 6) return "ERR bad frame";
    X_WT_.translation() = 1e-3 * Eigen::Vector3d(std::stod(f[0]), std::stod(f[1]), std::stod(f[2]));
    X_WT_.linear() = FromMitsubishiAbc({std::stod(f[3]), std::stod(f[4]), std::stod(f[5])});
    return "OK";
  }

  GraspHook grasp_;
  ReleaseHook release_;
  std::set<int> drop_after_, drop_before_;
  std::unique_ptr<TcpListener> listener_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0}, grasps_taken_{0};
  bool holding_ = false;
  Eigen::Isometry3d X_WT_ = Eigen::Isometry3d::Identity();
};

}  // namespace binpick::cell::testing
