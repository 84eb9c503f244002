#include "clients/cell/robot_config.h"

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "clients/cell/config_fields.h"
#include "clients/cell/rotation_conventions.h"

namespace binpick::cell {
namespace {

using Json = nlohmann::json;

std::chrono::milliseconds Milliseconds(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(1e3 * seconds));
}

// A TCP port the driver connects to.
absl::Status CheckPort(int port, const std::string& key) {
  if (port < 1 || port > 65535) return ConfigError(key, "must be a TCP port, 1 to 65535");
  return absl::OkStatus();
}

absl::StatusOr<RobotConfig> ParseSimulated(const Json& rj) {
  SimulatedRobotOptions o;
  std::vector<int> fail;
  const absl::Status read = FirstConfigError({ReadConfigField(rj, "fail_grasps", &fail, "robot."),
                                              ReadConfigField(rj, "fault_at_command", &o.fault_at_command, "robot.")});
  if (!read.ok()) return read;
  o.fail_grasps.insert(fail.begin(), fail.end());
  return o;
}

absl::StatusOr<RobotConfig> ParseUr(const Json& rj) {
  UrScriptDriverOptions o;
  std::string completion = "callback";
  double timeout_s = 30, margin_s = 0.5;
  const absl::Status read = FirstConfigError(
      {ReadConfigField(rj, "host", &o.host, "robot."), ReadConfigField(rj, "port", &o.port, "robot."),
       ReadConfigField(rj, "completion", &completion, "robot."),
       ReadConfigField(rj, "callback_host", &o.callback_host, "robot."),
       ReadConfigField(rj, "callback_bind", &o.callback_bind, "robot."),
       ReadConfigField(rj, "callback_port", &o.callback_port, "robot."),
       ReadConfigField(rj, "command_timeout_s", &timeout_s, "robot."),
       ReadConfigField(rj, "timed_margin_s", &margin_s, "robot."),
       ReadConfigField(rj, "gripper_output", &o.gripper_output, "robot."),
       ReadConfigField(rj, "gripper_close_level", &o.gripper_close_level, "robot."),
       ReadConfigField(rj, "suction_output", &o.suction_output, "robot."),
       ReadConfigField(rj, "gripper_settle_s", &o.gripper_settle_s, "robot.")});
  if (!read.ok()) return read;
  if (completion == "callback") o.completion = UrScriptDriverOptions::Completion::kCallback;
  else if (completion == "timed") o.completion = UrScriptDriverOptions::Completion::kTimed;
  else return ConfigError("robot.completion", "callback or timed");
  if (!(timeout_s > 0)) return ConfigError("robot.command_timeout_s", "must be > 0");
  o.command_timeout = Milliseconds(timeout_s);
  o.timed_margin = Milliseconds(margin_s);
  if (absl::Status s = CheckPort(o.port, "robot.port"); !s.ok()) return s;
  if (o.callback_port != 0) {
    if (absl::Status s = CheckPort(o.callback_port, "robot.callback_port"); !s.ok()) return s;
  }
  if (!(margin_s >= 0)) return ConfigError("robot.timed_margin_s", "must be >= 0");
  if (!(o.gripper_settle_s >= 0)) return ConfigError("robot.gripper_settle_s", "must be >= 0");
  return o;
}

absl::StatusOr<RobotConfig> ParseTcpLine(const Json& rj) {
  TcpLineDriverOptions o;
  std::string convention = "mitsubishi";
  double timeout_s = 10;
  const absl::Status read = FirstConfigError(
      {ReadConfigField(rj, "host", &o.host, "robot."), ReadConfigField(rj, "port", &o.port, "robot."),
       ReadConfigField(rj, "convention", &convention, "robot."),
       ReadConfigField(rj, "ack_timeout_s", &timeout_s, "robot."),
       ReadConfigField(rj, "move_l_frame", &o.move_l_frame, "robot."),
       ReadConfigField(rj, "move_j_frame", &o.move_j_frame, "robot."),
       ReadConfigField(rj, "gripper_frame", &o.gripper_frame, "robot."),
       ReadConfigField(rj, "wait_frame", &o.wait_frame, "robot."),
       ReadConfigField(rj, "open_word", &o.open_word, "robot."),
       ReadConfigField(rj, "close_word", &o.close_word, "robot."),
       ReadConfigField(rj, "suction_on_word", &o.suction_on_word, "robot."),
       ReadConfigField(rj, "suction_off_word", &o.suction_off_word, "robot."),
       ReadConfigField(rj, "ok_reply", &o.ok_reply, "robot."),
       ReadConfigField(rj, "error_prefix", &o.error_prefix, "robot."),
       ReadConfigField(rj, "max_speed_mm_s", &o.max_speed_mm_s, "robot.")});
  if (!read.ok()) return read;
  absl::StatusOr<RotationConvention> parsed = ParseRotationConvention(convention);
  if (!parsed.ok()) return ConfigError("robot.convention", std::string(parsed.status().message()));
  o.convention = *parsed;
  if (!(timeout_s > 0)) return ConfigError("robot.ack_timeout_s", "must be > 0");
  o.ack_timeout = Milliseconds(timeout_s);
  if (absl::Status s = CheckPort(o.port, "robot.port"); !s.ok()) return s;
  if (!(o.max_speed_mm_s > 0)) return ConfigError("robot.max_speed_mm_s", "must be > 0");
  return o;
}

}  // namespace

absl::StatusOr<RobotConfig> ParseRobotConfig(const Json& robot) {
  std::string kind;
  if (absl::Status s = ReadConfigField(robot, "kind", &kind, "robot."); !s.ok()) return s;
  if (kind == "simulated") return ParseSimulated(robot);
  if (kind == "ur") return ParseUr(robot);
  if (kind == "tcp_line") return ParseTcpLine(robot);
  return ConfigError("robot.kind", "simulated, ur or tcp_line");
}

}  // namespace binpick::cell
