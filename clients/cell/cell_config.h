#pragma once
// binpick-cell's configuration: one JSON file naming the server, the cell, part and gripper, the place pose, the
// loop's limits, the sensor source and the robot (main --help lists the keys; README "Cells"). Parsing checks
// every value and names the key of the first bad one; nothing is opened or connected here (cell_rig.h builds the
// sensor and robot). Stateless.

#include <string>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "clients/cell/cell_loop_options.h"
#include "clients/cell/robot_config.h"
#include "clients/cell/sensor_config.h"
#include "clients/cpp/binpick_client.h"

namespace binpick::cell {

// The whole binpick-cell configuration.
struct CellConfig {
  client::ClientOptions server;  // "server", "token" | "token_file"; its timeout = rpc_timeout_s
  CellLoopOptions loop;          // the other top-level keys
  SensorConfig sensor;           // "sensor": {"kind": "folder" | "depth_folder" | "synthetic_belt" | .._bin, ..}
  RobotConfig robot;             // "robot": {"kind": "simulated" | "ur" | "tcp_line", ..}
};

// Parses and checks the configuration `json`. InvalidArgument "config: <key>: <what>" naming the first bad key
// (a token_file that cannot be read included). `base_dir` resolves relative paths (token_file, sensor path / files /
// mesh / intrinsics / record_dir).
absl::StatusOr<CellConfig> ParseCellConfig(const nlohmann::json& json, const std::string& base_dir);

// Reads the configuration file at `path` and parses it (relative paths from the file's folder). NotFound
// "cannot read <path>"; InvalidArgument "<path> is not valid JSON: ..." (one JSON value, nothing after it) or
// ParseCellConfig's error.
absl::StatusOr<CellConfig> LoadCellConfig(const std::string& path);

}  // namespace binpick::cell
