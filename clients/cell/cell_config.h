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
  // "server", "token" | "token_file", "tls", "ca_cert", "client_cert" + "client_key" (PEM files, read here);
  // its timeout = rpc_timeout_s
  client::ClientOptions server;
  CellLoopOptions loop;          // the other top-level keys ("workspace" also goes to the robot's options)
  SensorConfig sensor;           // "sensor": {"kind": "folder" | "depth_folder" | "synthetic_belt" | .._bin, ..}
  RobotConfig robot;             // "robot": {"kind": "simulated" | "ur" | "tcp_line", ..}
};

// Parses and checks the configuration `json`. InvalidArgument "config: <key>: <what>" naming the first bad key
// (a token_file or PEM file that cannot be read included; "workspace" missing for a ur or tcp_line robot; a place
// pose outside it). `base_dir` resolves relative paths (token_file, ca_cert, client_cert, client_key, sensor path /
// files / mesh / intrinsics / record_dir).
absl::StatusOr<CellConfig> ParseCellConfig(const nlohmann::json& json, const std::string& base_dir);

// Reads the configuration file at `path` and parses it (relative paths from the file's folder). NotFound
// "cannot read <path>"; InvalidArgument "<path> is not valid JSON: ..." (one JSON value, nothing after it) or
// ParseCellConfig's error.
absl::StatusOr<CellConfig> LoadCellConfig(const std::string& path);

}  // namespace binpick::cell
