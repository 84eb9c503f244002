#include "clients/cell/tcp_line_driver.h"

#include <cmath>
#include <cstdio>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "clients/cell/line_pose_reply.h"

namespace binpick::cell {
namespace {

// A printf conversion for a number from the FMT part of "{name:FMT}": ".Nf", "f", "d", "e" with optional width.
absl::StatusOr<std::string> FormatNumber(double value, const std::string& fmt) {
  if (!std::isfinite(value)) return absl::InvalidArgumentError("is not a finite number: refusing to send it");
  std::string spec = fmt.empty() ? ".6g" : fmt;
  const char conv = spec.back();
  if (conv != 'f' && conv != 'd' && conv != 'e' && conv != 'g') {
    return absl::InvalidArgumentError("number format '" + fmt + "' must end in f, d, e or g");
  }
  // [flags][width][.precision]: flags among "+- 0", width and precision of at most 2 digits each. A longer one
  // could not fit the 64-character field anyway, and printf would first allocate it (".1430254117f": 5.7 GB).
  const auto bad = [&fmt] { return absl::InvalidArgumentError("bad number format '" + fmt + "'"); };
  const size_t body = spec.size() - 1;
  size_t at = 0;
  while (at < body && (spec[at] == '+' || spec[at] == '-' || spec[at] == ' ' || spec[at] == '0')) ++at;
  const auto digits = [&] {
    size_t n = 0;
    while (at < body && std::isdigit(static_cast<unsigned char>(spec[at]))) ++at, ++n;
    return n;
  };
  if (digits() > 2) return bad();
  if (at < body && spec[at] == '.') {
    ++at;
    if (digits() > 2) return bad();
  }
  if (at != body) return bad();
  if (conv == 'd' && std::abs(value) > 9e18) return absl::InvalidArgumentError("is too large for an integer field");
  char buf[64];
  int written = 0;
  if (conv == 'd') {
    const std::string f = "%" + spec.substr(0, spec.size() - 1) + "lld";
    written = std::snprintf(buf, sizeof(buf), f.c_str(), static_cast<long long>(std::llround(value)));
  } else {
    const std::string f = "%" + spec;
    written = std::snprintf(buf, sizeof(buf), f.c_str(), value);
  }
  if (written < 0 || static_cast<size_t>(written) >= sizeof(buf)) {
    return absl::InvalidArgumentError(absl::StrCat("would take ", written, " characters with format '", fmt,
                                                   "' (at most ", sizeof(buf) - 1, "): refusing to cut it"));
  }
  std::string out = buf;
  // "-0.00" would tell a robot nothing new; print "0.00".
  if (out.size() > 1 && out[0] == '-' && out.find_first_not_of("-0. ") == std::string::npos) out.erase(0, 1);
  return out;
}

}  // namespace

TcpLineDriver::TcpLineDriver(TcpLineDriverOptions options) : options_(std::move(options)) {}

absl::StatusOr<std::string> TcpLineDriver::FormatFrame(const std::string& templ,
                                                       const std::map<std::string, double>& numbers,
                                                       const std::map<std::string, std::string>& words) {
  std::string out;
  for (size_t i = 0; i < templ.size(); ++i) {
    const char c = templ[i];
    if (c == '{' && i + 1 < templ.size() && templ[i + 1] == '{') {
      out += '{';
      ++i;
      continue;
    }
    if (c == '}' && i + 1 < templ.size() && templ[i + 1] == '}') {
      out += '}';
      ++i;
      continue;
    }
    if (c == '}') return absl::InvalidArgumentError("unbalanced '}' in frame template '" + templ + "'");
    if (c != '{') {
      out += c;
      continue;
    }
    const size_t close = templ.find('}', i);
    if (close == std::string::npos) return absl::InvalidArgumentError("unclosed '{' in frame template '" + templ + "'");
    const std::string field = templ.substr(i + 1, close - i - 1);
    const size_t colon = field.find(':');
    const std::string name = field.substr(0, colon);
    const std::string fmt = colon == std::string::npos ? "" : field.substr(colon + 1);
    if (auto it = numbers.find(name); it != numbers.end()) {
      absl::StatusOr<std::string> s = FormatNumber(it->second, fmt);
      if (!s.ok()) return absl::InvalidArgumentError(absl::StrCat("field {", name, "} ", s.status().message()));
      out += *s;
    } else if (auto w = words.find(name); w != words.end()) {
      out += w->second;
    } else {
      return absl::InvalidArgumentError(absl::StrCat("unknown field {", name, "} in frame template '", templ, "'"));
    }
    i = close;
  }
  return out;
}

std::map<std::string, double> TcpLineDriver::PoseFields(const Eigen::Isometry3d& X_WT, RotationConvention convention) {
  const Eigen::Vector3d p = X_WT.translation();
  std::map<std::string, double> f = {{"x_m", p.x()},         {"y_m", p.y()},         {"z_m", p.z()},
                                     {"x_mm", 1e3 * p.x()}, {"y_mm", 1e3 * p.y()}, {"z_mm", 1e3 * p.z()}};
  const Eigen::Matrix3d R_WT = X_WT.linear();
  switch (convention) {
    case RotationConvention::kUrRotationVector: {
      const UrRotationVector r = ToUrRotationVector(R_WT);
      f["rx"] = r.rx, f["ry"] = r.ry, f["rz"] = r.rz;
      break;
    }
    case RotationConvention::kAbbQuaternion: {
      const AbbQuaternion q = ToAbbQuaternion(R_WT);
      f["q1"] = q.q1, f["q2"] = q.q2, f["q3"] = q.q3, f["q4"] = q.q4;
      break;
    }
    case RotationConvention::kKukaAbc: {
      const KukaAbc a = ToKukaAbc(R_WT);
      f["a_deg"] = a.a_deg, f["b_deg"] = a.b_deg, f["c_deg"] = a.c_deg;
      break;
    }
    case RotationConvention::kFanucWpr: {
      const FanucWpr w = ToFanucWpr(R_WT);
      f["w_deg"] = f["a_deg"] = w.w_deg;
      f["p_deg"] = f["b_deg"] = w.p_deg;
      f["r_deg"] = f["c_deg"] = w.r_deg;
      break;
    }
    case RotationConvention::kMitsubishiAbc: {
      const MitsubishiAbc a = ToMitsubishiAbc(R_WT);
      f["a_deg"] = a.a_deg, f["b_deg"] = a.b_deg, f["c_deg"] = a.c_deg;
      break;
    }
  }
  return f;
}

absl::Status TcpLineDriver::Fail(absl::Status status) {
  status_.failed = true;
  status_.error = status.ToString();
  if (absl::IsUnavailable(status)) {
    status_.connected = false;
    connection_.Close();
  }
  return status;
}

absl::Status TcpLineDriver::Connect() {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  if (connection_.is_open()) return absl::OkStatus();
  // Check every template once with the fields it will get.
  const std::map<std::string, double> pose = PoseFields(Eigen::Isometry3d::Identity(), options_.convention);
  std::map<std::string, double> move = pose;
  move["speed_mm_s"] = move["speed_pct"] = move["seq"] = 0;
  for (const std::string* t : {&options_.move_l_frame, &options_.move_j_frame}) {
    if (auto s = FormatFrame(*t, move, {}); !s.ok()) return s.status();
  }
  if (auto s = FormatFrame(options_.gripper_frame, {{"seq", 0}}, {{"gripper", "X"}}); !s.ok()) return s.status();
  if (auto s = FormatFrame(options_.wait_frame, {{"seq", 0}, {"ms", 0}}, {}); !s.ok()) return s.status();
  if (auto s = FormatFrame(options_.pose_query_frame, {{"seq", 0}}, {}); !s.ok()) return s.status();
  absl::StatusOr<TcpConnection> c = TcpConnection::Connect(options_.host, options_.port, options_.connect_timeout,
                                                          options_.resolver);
  if (!c.ok()) return c.status();
  connection_ = std::move(*c);
  status_.connected = true;
  return absl::OkStatus();
}

absl::Status TcpLineDriver::Reconnect() {
  return ReconnectLostLink(&status_, connection_.is_open(), [this] {
    connection_.Close();
    return Connect();
  });
}

absl::StatusOr<std::string> TcpLineDriver::SendAndReadLine(const std::string& frame, std::string* shown) {
  if (status_.failed) return absl::FailedPreconditionError("robot driver failed earlier: " + status_.error);
  if (!connection_.is_open()) return absl::FailedPreconditionError("TCP-line driver is not connected");
  // Anything the robot said unasked before this frame (e.g. it closed the connection) counts now.
  std::string unasked;
  if (absl::Status s = connection_.ReadAvailable(std::chrono::milliseconds(0), &unasked); !s.ok()) {
    if (absl::IsResourceExhausted(s)) return Fail(absl::AbortedError("robot " + options_.host + ": " + s.ToString()));
    return Fail(absl::UnavailableError(absl::StrCat("robot ", options_.host, ":", options_.port,
                                                    " closed the connection")));
  }
  if (!unasked.empty()) {
    std::string line = unasked.substr(0, unasked.find('\n'));
    return Fail(absl::AbortedError("robot sent an unexpected line before any frame: '" + line + "'"));
  }
  if (absl::Status s = connection_.SendAll(frame); !s.ok()) {
    return Fail(absl::UnavailableError(absl::StrCat("robot ", options_.host, ":", options_.port, ": ", s.message())));
  }
  const auto deadline = std::chrono::steady_clock::now() + options_.ack_timeout;
  absl::StatusOr<std::string> line = connection_.ReadLine(deadline);
  *shown = frame;
  while (!shown->empty() && (shown->back() == '\n' || shown->back() == '\r')) shown->pop_back();
  if (absl::IsDeadlineExceeded(line.status())) {
    return Fail(absl::DeadlineExceededError(absl::StrCat("robot did not answer '", *shown, "' within ",
                                                         options_.ack_timeout.count(), " ms")));
  }
  if (absl::IsResourceExhausted(line.status())) {
    return Fail(
        absl::AbortedError(absl::StrCat("robot answered '", *shown, "' with garbage: ", line.status().message())));
  }
  if (!line.ok()) {
    return Fail(absl::UnavailableError(absl::StrCat("robot ", options_.host, ":", options_.port,
                                                    " closed the connection while executing '", *shown, "'")));
  }
  absl::string_view reply = absl::StripAsciiWhitespace(*line);
  if (absl::ConsumePrefix(&reply, options_.error_prefix)) {
    return Fail(absl::AbortedError(absl::StrCat("robot refused '", *shown, "': ", absl::StripAsciiWhitespace(reply))));
  }
  return std::string(absl::StripAsciiWhitespace(*line));
}

absl::Status TcpLineDriver::Exchange(const std::string& frame, std::string* reply_rest) {
  std::string shown;
  absl::StatusOr<std::string> line = SendAndReadLine(frame, &shown);
  if (!line.ok()) return line.status();
  absl::string_view reply = *line;
  if (!absl::ConsumePrefix(&reply, options_.ok_reply) || (!reply.empty() && reply.front() != ' ')) {
    return Fail(absl::AbortedError(absl::StrCat("robot answered '", *line, "' to '", shown, "' (expected ",
                                                options_.ok_reply, " or ", options_.error_prefix, " <text>)")));
  }
  *reply_rest = std::string(absl::StripAsciiWhitespace(reply));
  ++status_.commands_done;
  ++seq_;
  return absl::OkStatus();
}

absl::StatusOr<Eigen::Isometry3d> TcpLineDriver::FlangePoseAtCapture() {
  absl::StatusOr<std::string> frame = FormatFrame(options_.pose_query_frame, {{"seq", seq_ + 1}}, {});
  if (!frame.ok()) return frame.status();
  std::string shown;
  absl::StatusOr<std::string> line = SendAndReadLine(*frame, &shown);
  if (!line.ok()) return line.status();
  absl::StatusOr<Eigen::Isometry3d> X_WE = ParseLinePoseReply(*line, options_.pose_reply, options_.convention);
  if (!X_WE.ok()) {
    return Fail(absl::AbortedError(absl::StrCat("robot answered '", line->substr(0, 120), "' to '", shown,
                                                "': ", X_WE.status().message())));
  }
  ++status_.commands_done;
  ++seq_;
  return X_WE;
}

absl::Status TcpLineDriver::Move(const std::string& templ, const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) {
  if (absl::Status s = CheckMove(X_WT, options_.workspace); !s.ok()) return s;
  std::map<std::string, double> fields = PoseFields(X_WT, options_.convention);
  fields["speed_mm_s"] = 1e3 * speed.linear_m_per_s;
  fields["speed_pct"] = std::clamp(100.0 * 1e3 * speed.linear_m_per_s / options_.max_speed_mm_s, 0.0, 100.0);
  fields["seq"] = seq_ + 1;
  absl::StatusOr<std::string> frame = FormatFrame(templ, fields, {});
  if (!frame.ok()) return frame.status();
  std::string rest;
  return Exchange(*frame, &rest);
}

absl::Status TcpLineDriver::MoveL(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) {
  return Move(options_.move_l_frame, X_WT, speed);
}

absl::Status TcpLineDriver::MoveJ(const Eigen::Isometry3d& X_WT, const MotionSpeed& speed) {
  return Move(options_.move_j_frame, X_WT, speed);
}

absl::Status TcpLineDriver::Gripper(GripperCommand command) {
  std::string word;
  switch (command) {
    case GripperCommand::kOpen: word = options_.open_word; break;
    case GripperCommand::kClose: word = options_.close_word; break;
    case GripperCommand::kSuctionOn: word = options_.suction_on_word; break;
    case GripperCommand::kSuctionOff: word = options_.suction_off_word; break;
  }
  absl::StatusOr<std::string> frame = FormatFrame(options_.gripper_frame, {{"seq", seq_ + 1}}, {{"gripper", word}});
  if (!frame.ok()) return frame.status();
  std::string rest;
  absl::Status s = Exchange(*frame, &rest);
  if (!s.ok()) return s;
  if (command == GripperCommand::kClose || command == GripperCommand::kSuctionOn) {
    status_.hold = rest == "HOLDING" ? HoldState::kHolding : rest == "EMPTY" ? HoldState::kEmpty : HoldState::kUnknown;
  } else {
    status_.hold = HoldState::kUnknown;
  }
  return absl::OkStatus();
}

absl::Status TcpLineDriver::Wait(std::chrono::milliseconds duration) {
  absl::StatusOr<std::string> frame =
      FormatFrame(options_.wait_frame, {{"seq", seq_ + 1}, {"ms", static_cast<double>(duration.count())}}, {});
  if (!frame.ok()) return frame.status();
  std::string rest;
  return Exchange(*frame, &rest);
}

}  // namespace binpick::cell
