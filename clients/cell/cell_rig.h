#pragma once
// The sensor source and robot driver a parsed configuration names, built and wired: when the sensor is the
// synthetic belt or bin and the robot is simulated, the robot's gripper acts on the belt / bin (a simulated cell).
// The rig owns both; one cell loop uses them.

#include <memory>

#include "absl/status/statusor.h"
#include "clients/cell/cell_config.h"
#include "clients/cell/robot_driver.h"
#include "clients/cell/sensor_source.h"
#include "clients/cell/simulated_robot.h"
#include "clients/cell/synthetic_bin_source.h"

namespace binpick::cell {

// The parts built from a configuration.
struct CellRig {
  std::unique_ptr<SensorSource> sensor;
  std::unique_ptr<RobotDriver> robot;
  SyntheticBeltSource* belt = nullptr;       // when the sensor is the synthetic belt
  SyntheticBinSource* bin = nullptr;         // when the sensor is the synthetic bin
  SimulatedRobot* simulated = nullptr;       // when the robot is simulated
};

// Opens the sensor source (a replay folder must exist, a mesh must load, record_dir is created) and makes the
// robot driver (not connected yet). The sources' own errors (NotFound, InvalidArgument) pass through.
absl::StatusOr<CellRig> BuildCellRig(const CellConfig& config);

}  // namespace binpick::cell
