#pragma once
// The "robot" object of binpick-cell's configuration, parsed and checked: which driver moves the robot and its
// options. Stateless.

#include <variant>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "clients/cell/simulated_robot.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cell/ur_script_driver.h"

namespace binpick::cell {

// One robot driver's options: the in-process simulated robot (kind "simulated"), a Universal Robots arm (kind
// "ur") or a TCP line protocol robot/PLC (kind "tcp_line").
using RobotConfig = std::variant<SimulatedRobotOptions, UrScriptDriverOptions, TcpLineDriverOptions>;

// Parses `robot` ({"kind": ..., options}; main --help lists the keys). InvalidArgument naming the key
// ("config: robot.completion: callback or timed") on a bad kind, a wrong type or a value out of range.
absl::StatusOr<RobotConfig> ParseRobotConfig(const nlohmann::json& robot);

}  // namespace binpick::cell
