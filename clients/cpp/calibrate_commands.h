#pragma once
// `binpick calibrate areas|hand-eye|pattern` and the helpers they share with `calibrate verify` (formats in
// README, "Calibration").

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.pb.h"
#include "clients/cpp/binpick_client.h"

namespace binpick::client {

// Adds areas, hand-eye and pattern under the `calibrate` subcommand that AddPickCommands made (same
// conventions: exit code 0, the gRPC code, or 2 for local input errors).
void AddCalibrateCommands(CLI::App* calibrate, const ClientOptions* options, const bool* json, int* exit_code);

// Hand-eye stations CSV: one station a line,
// flange_x_mm,flange_y_mm,flange_z_mm,flange_qw,flange_qx,flange_qy,flange_qz,
// pattern_x_mm,pattern_y_mm,pattern_z_mm,pattern_qw,pattern_qx,pattern_qy,pattern_qz
// (X_WE reported by the robot, X_SP measured by the sensor); '#' comments and one header line allowed.
absl::StatusOr<std::vector<binpick::v1::HandEyeSample>> ReadHandEyeSamplesCsv(const std::string& path);

}  // namespace binpick::client
