#include "clients/cell/cell_config.h"

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <utility>
#include <variant>
#include <vector>

#include "absl/strings/str_cat.h"
#include "clients/cell/config_fields.h"
#include "engine/common/file_contents.h"

namespace binpick::cell {
namespace {

using Json = nlohmann::json;

// Top-level keys that are not CellLoopOptions / ClientOptions fields as they stand.
struct TopLevelKeys {
  std::string token_file;
  double rpc_timeout_s = 10.0;
  double reconnect_backoff_s = 0.5;
  std::string gripper_kind = "parallel";
  std::string ca_cert, client_cert, client_key;  // PEM file paths (TLS)
};

absl::Status ReadTopLevelFields(const Json& j, CellConfig* c, TopLevelKeys* keys) {
  CellLoopOptions& loop = c->loop;
  return FirstConfigError(
      {ReadConfigField(j, "server", &c->server.address), ReadConfigField(j, "token", &c->server.token),
       ReadConfigField(j, "token_file", &keys->token_file), ReadConfigField(j, "cell", &loop.cell),
       ReadConfigField(j, "part", &loop.part), ReadConfigField(j, "gripper", &loop.gripper),
       ReadConfigField(j, "gripper_kind", &keys->gripper_kind),
       ReadConfigField(j, "pre_grasp_offset_m", &loop.pre_grasp_offset_m),
       ReadConfigField(j, "retreat_height_m", &loop.retreat_height_m),
       ReadConfigField(j, "max_cycles", &loop.max_cycles),
       ReadConfigField(j, "picks_per_scan", &loop.picks_per_scan),
       ReadConfigField(j, "report_outcomes", &loop.report_outcomes),
       ReadConfigField(j, "max_empty_scans", &loop.max_empty_scans),
       ReadConfigField(j, "max_shakes", &loop.max_shakes),
       ReadConfigField(j, "max_failed_grasps_in_a_row", &loop.max_failed_grasps_in_a_row),
       ReadConfigField(j, "rpc_timeout_s", &keys->rpc_timeout_s), ReadConfigField(j, "tls", &c->server.tls),
       ReadConfigField(j, "ca_cert", &keys->ca_cert), ReadConfigField(j, "client_cert", &keys->client_cert),
       ReadConfigField(j, "client_key", &keys->client_key), ReadConfigField(j, "max_reconnects", &loop.max_reconnects),
       ReadConfigField(j, "reconnect_backoff_s", &keys->reconnect_backoff_s)});
}

// Resource names and the gripper kind.
absl::Status CheckNames(const TopLevelKeys& keys, CellLoopOptions* loop) {
  if (loop->cell.rfind("cells/", 0) != 0) return ConfigError("cell", "must be \"cells/{cell}\"");
  if (!loop->part.empty() && loop->part.rfind("parts/", 0) != 0) return ConfigError("part", "must be \"parts/{part}\"");
  if (!loop->gripper.empty() && loop->gripper.rfind("grippers/", 0) != 0) {
    return ConfigError("gripper", "must be \"grippers/{gripper}\"");
  }
  if (keys.gripper_kind != "parallel" && keys.gripper_kind != "vacuum") {
    return ConfigError("gripper_kind", "parallel or vacuum");
  }
  loop->suction = keys.gripper_kind == "vacuum";
  return absl::OkStatus();
}

// The first word of the file (a token and maybe a newline), as the token.
absl::StatusOr<std::string> ReadTokenFile(const std::string& path) {
  const absl::StatusOr<std::string> contents = ReadFileContents(path);
  std::string token;
  if (contents.ok()) std::istringstream(*contents) >> token;
  if (token.empty()) return ConfigError("token_file", "cannot read " + path);
  return token;
}

// One PEM file named by the config key `key`: its bytes (InvalidArgument naming the key when unreadable or not PEM).
absl::StatusOr<std::string> ReadPemFile(const std::string& key, const std::string& path) {
  absl::StatusOr<std::string> pem = ReadFileContents(path);
  if (!pem.ok()) return ConfigError(key, "cannot read " + path);
  if (pem->find("-----BEGIN ") == std::string::npos) return ConfigError(key, path + " is not a PEM file");
  return pem;
}

// "tls", "ca_cert" (trusted roots; default the system's), "client_cert" + "client_key" (mTLS): the PEM files read
// into the client options. Certificates without "tls": true are refused (they would be silently unused).
absl::Status ReadTls(const TopLevelKeys& keys, const std::string& base_dir, client::ClientOptions* server) {
  const std::pair<const char*, const std::string*> files[] = {
      {"ca_cert", &keys.ca_cert}, {"client_cert", &keys.client_cert}, {"client_key", &keys.client_key}};
  for (const auto& [key, path] : files) {
    if (!path->empty() && !server->tls) return ConfigError(key, "needs \"tls\": true");
  }
  if (keys.client_cert.empty() != keys.client_key.empty()) {
    return ConfigError(keys.client_cert.empty() ? "client_cert" : "client_key",
                       "client_cert and client_key go together (mTLS)");
  }
  std::string* pems[] = {&server->ca_cert_pem, &server->client_cert_pem, &server->client_key_pem};
  for (int i = 0; i < 3; ++i) {
    if (files[i].second->empty()) continue;
    absl::StatusOr<std::string> pem = ReadPemFile(files[i].first, ResolveConfigPath(base_dir, *files[i].second));
    if (!pem.ok()) return pem.status();
    *pems[i] = *std::move(pem);
  }
  return absl::OkStatus();
}

// The loop's distances and limits.
absl::Status CheckLoopLimits(const CellLoopOptions& loop) {
  if (!(loop.pre_grasp_offset_m >= 0)) return ConfigError("pre_grasp_offset_m", "must be >= 0");
  if (!(loop.retreat_height_m >= 0)) return ConfigError("retreat_height_m", "must be >= 0");
  if (loop.max_cycles < 0) return ConfigError("max_cycles", "must be >= 0 (0 = no limit)");
  if (loop.max_empty_scans < 1) return ConfigError("max_empty_scans", "must be >= 1");
  if (loop.max_failed_grasps_in_a_row < 1) return ConfigError("max_failed_grasps_in_a_row", "must be >= 1");
  if (loop.picks_per_scan < 1) return ConfigError("picks_per_scan", "must be >= 1 (grasps taken from one scan)");
  if (loop.max_shakes < 0) return ConfigError("max_shakes", "must be >= 0 (0 = never shake the bin)");
  return absl::OkStatus();
}

// An optional speed object {linear_m_per_s, linear_m_per_s2, joint_rad_per_s, joint_rad_per_s2}, each > 0.
absl::Status ReadSpeed(const Json& j, const std::string& key, MotionSpeed* speed) {
  if (!j.contains(key)) return absl::OkStatus();
  const Json& sj = j.at(key);
  if (!sj.is_object()) return ConfigError(key, "must be an object");
  for (auto [name, field] : {std::pair<const char*, double*>{"linear_m_per_s", &speed->linear_m_per_s},
                             {"linear_m_per_s2", &speed->linear_m_per_s2},
                             {"joint_rad_per_s", &speed->joint_rad_per_s},
                             {"joint_rad_per_s2", &speed->joint_rad_per_s2}}) {
    if (absl::Status s = ReadConfigField(sj, name, field, key + "."); !s.ok()) return s;
    if (!(*field > 0)) return ConfigError(key + "." + name, "must be > 0");
  }
  return absl::OkStatus();
}

// Eye-in-hand: "scan_stations": [pose, ...] (flange poses X_WE the robot scans from, in turn) and "X_ET" (the TCP in
// the flange; default identity).
absl::Status ReadScanStations(const Json& j, CellLoopOptions* loop) {
  if (j.contains("X_ET")) {
    absl::StatusOr<Eigen::Isometry3d> X_ET = ConfigPose(j.at("X_ET"), "X_ET");
    if (!X_ET.ok()) return X_ET.status();
    loop->X_ET = *X_ET;
  }
  if (!j.contains("scan_stations")) return absl::OkStatus();
  const Json& stations = j.at("scan_stations");
  if (!stations.is_array() || stations.empty()) {
    return ConfigError("scan_stations", "must be a non-empty list of flange poses X_WE");
  }
  for (size_t i = 0; i < stations.size(); ++i) {
    absl::StatusOr<Eigen::Isometry3d> X_WE = ConfigPose(stations[i], absl::StrCat("scan_stations[", i, "]"));
    if (!X_WE.ok()) return X_WE.status();
    loop->scan_stations.push_back(*X_WE);
  }
  return absl::OkStatus();
}

// The place pose, the scan stations and the speeds.
absl::Status ReadMotion(const Json& j, CellLoopOptions* loop) {
  if (!j.contains("place_X_WT")) return ConfigError("place_X_WT", "is required (TCP pose where parts are released)");
  absl::StatusOr<Eigen::Isometry3d> X_W_place = ConfigPose(j.at("place_X_WT"), "place_X_WT");
  if (!X_W_place.ok()) return X_W_place.status();
  loop->X_W_place = *X_W_place;
  if (absl::Status s = ReadScanStations(j, loop); !s.ok()) return s;
  if (absl::Status s = ReadSpeed(j, "approach_speed", &loop->approach_speed); !s.ok()) return s;
  return ReadSpeed(j, "contact_speed", &loop->contact_speed);
}

// The sensor and robot objects.
absl::Status ReadDevices(const Json& j, const std::string& base_dir, CellConfig* c) {
  if (!j.contains("sensor") || !j.at("sensor").is_object()) {
    return ConfigError("sensor", "is required (an object with kind)");
  }
  if (!j.contains("robot") || !j.at("robot").is_object()) {
    return ConfigError("robot", "is required (an object with kind)");
  }
  absl::StatusOr<SensorConfig> sensor = ParseSensorConfig(j.at("sensor"), base_dir);
  if (!sensor.ok()) return sensor.status();
  c->sensor = std::move(*sensor);
  absl::StatusOr<RobotConfig> robot = ParseRobotConfig(j.at("robot"));
  if (!robot.ok()) return robot.status();
  c->robot = std::move(*robot);
  return absl::OkStatus();
}

// "workspace": {"min_m": [x, y, z], "max_m": [x, y, z], "max_tilt_deg": T}: the box in W the TCP must stay in and
// the largest approach tilt from straight down. Required for a real robot; the simulated one defaults to MoveLimits.
absl::Status ReadWorkspace(const Json& j, bool real_robot, MoveLimits* limits) {
  if (!j.contains("workspace")) {
    if (!real_robot) return absl::OkStatus();
    return ConfigError("workspace", "is required for a real robot: {\"min_m\": [x, y, z], \"max_m\": [x, y, z], "
                                    "\"max_tilt_deg\": T}, the box in world (robot base) the TCP must stay in and "
                                    "the largest approach tilt from straight down");
  }
  const Json& wj = j.at("workspace");
  if (!wj.is_object()) return ConfigError("workspace", "must be an object {min_m, max_m, max_tilt_deg}");
  std::vector<double> min_m, max_m;
  absl::Status read =
      FirstConfigError({ReadConfigField(wj, "min_m", &min_m, "workspace."),
                        ReadConfigField(wj, "max_m", &max_m, "workspace."),
                        ReadConfigField(wj, "max_tilt_deg", &limits->max_tilt_deg, "workspace.")});
  if (!read.ok()) return read;
  if (min_m.size() != 3) return ConfigError("workspace.min_m", "needs 3 numbers (x, y, z in metres)");
  if (max_m.size() != 3) return ConfigError("workspace.max_m", "needs 3 numbers (x, y, z in metres)");
  if (!wj.contains("max_tilt_deg")) return ConfigError("workspace.max_tilt_deg", "is required (degrees, 0 = down)");
  limits->min_m = Eigen::Vector3d(min_m[0], min_m[1], min_m[2]);
  limits->max_m = Eigen::Vector3d(max_m[0], max_m[1], max_m[2]);
  if (absl::Status s = CheckMoveLimits(*limits); !s.ok()) return ConfigError("workspace", std::string(s.message()));
  return absl::OkStatus();
}

// Gives the loop's workspace to the robot driver too (each move is checked again there) and checks the place
// moves once: a place pose outside the workspace would refuse every grasp.
absl::Status ApplyWorkspace(const MoveLimits& limits, CellConfig* c) {
  std::visit([&](auto& robot) { robot.workspace = limits; }, c->robot);
  const Eigen::Isometry3d X_WT_above_place =
      Eigen::Translation3d(0, 0, c->loop.retreat_height_m) * c->loop.X_W_place;
  for (const auto& [name, X] : {std::pair<const char*, Eigen::Isometry3d>{"place", c->loop.X_W_place},
                                {"above place (retreat_height_m)", X_WT_above_place}}) {
    const absl::Status s = CheckMove(X, limits, name);
    if (!s.ok()) return ConfigError("place_X_WT", std::string(s.message()));
  }
  // A station the TCP may not reach would stop the loop at its first scan.
  for (size_t i = 0; i < c->loop.scan_stations.size(); ++i) {
    const absl::Status s = CheckMove(c->loop.scan_stations[i] * c->loop.X_ET, limits, "scan station (X_WE * X_ET)");
    if (!s.ok()) return ConfigError(absl::StrCat("scan_stations[", i, "]"), std::string(s.message()));
  }
  if (auto* simulated = std::get_if<SimulatedRobotOptions>(&c->robot)) simulated->X_ET = c->loop.X_ET;
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CellConfig> ParseCellConfig(const Json& j, const std::string& base_dir) {
  if (!j.is_object()) return ConfigError("top level", "must be a JSON object");
  CellConfig c;
  TopLevelKeys keys;
  c.loop.gripper_kind_from_server = !j.contains("gripper_kind");
  if (absl::Status s = ReadTopLevelFields(j, &c, &keys); !s.ok()) return s;
  if (absl::Status s = CheckNames(keys, &c.loop); !s.ok()) return s;
  if (!keys.token_file.empty()) {
    absl::StatusOr<std::string> token = ReadTokenFile(ResolveConfigPath(base_dir, keys.token_file));
    if (!token.ok()) return token.status();
    c.server.token = *std::move(token);
  }
  if (absl::Status s = ReadTls(keys, base_dir, &c.server); !s.ok()) return s;
  if (const absl::StatusOr<std::string> target = client::ChannelTarget(c.server.address); !target.ok()) {
    return ConfigError("server", std::string(target.status().message()));
  }
  if (absl::Status s = CheckLoopLimits(c.loop); !s.ok()) return s;
  if (!(keys.rpc_timeout_s > 0)) return ConfigError("rpc_timeout_s", "must be > 0");
  if (c.loop.max_reconnects < 0) return ConfigError("max_reconnects", "must be >= 0 (0 = stop at a dropped link)");
  if (!(keys.reconnect_backoff_s > 0 && keys.reconnect_backoff_s <= 60)) {
    return ConfigError("reconnect_backoff_s", "must be > 0 and <= 60");
  }
  c.loop.reconnect_backoff = std::chrono::milliseconds(static_cast<int64_t>(1e3 * keys.reconnect_backoff_s));
  c.loop.rpc_timeout = std::chrono::milliseconds(static_cast<int64_t>(1e3 * keys.rpc_timeout_s));
  c.server.timeout = c.loop.rpc_timeout;
  if (absl::Status s = ReadMotion(j, &c.loop); !s.ok()) return s;
  if (absl::Status s = ReadDevices(j, base_dir, &c); !s.ok()) return s;
  const bool real_robot = !std::holds_alternative<SimulatedRobotOptions>(c.robot);
  if (absl::Status s = ReadWorkspace(j, real_robot, &c.loop.workspace); !s.ok()) return s;
  if (absl::Status s = ApplyWorkspace(c.loop.workspace, &c); !s.ok()) return s;
  return c;
}

absl::StatusOr<CellConfig> LoadCellConfig(const std::string& path) {
  const absl::StatusOr<std::string> text = ReadFileContents(path);
  if (!text.ok()) return absl::NotFoundError("cannot read " + path);
  Json json;
  try {
    json = Json::parse(*text);
  } catch (const Json::exception& e) {
    return absl::InvalidArgumentError(path + " is not valid JSON: " + e.what());
  }
  return ParseCellConfig(json, std::filesystem::absolute(path).parent_path().string());
}

}  // namespace binpick::cell
