#pragma once
// The "sensor" object of binpick-cell's configuration, parsed and checked: which source the cell acquires from and
// its options, paths resolved against the configuration file's folder. Stateless.

#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "clients/cell/sensor_source.h"
#include "clients/cell/synthetic_bin_source.h"

namespace binpick::cell {

// Recorded images replayed in order (kind "folder"; kind "depth_folder" for 16-bit depth PNGs).
struct FolderReplayConfig {
  bool depth = false;               // depth_folder: each PNG sent as a depth image with its intrinsics
  std::string path;                 // a folder (its images in name order), or
  std::vector<std::string> files;   // a list of files in that order: exactly one of the two is given
  std::string intrinsics;           // depth: the intrinsics file for PNGs without a .json beside them
};

// Recorded point clouds replayed in order (kind "cloud_folder", cloud_folder_source.h).
struct CloudFolderConfig {
  std::string path;                 // a folder (its .ply/.pcd files in name order), or
  std::vector<std::string> files;   // a list of files in that order: exactly one of the two is given
  double metres_per_unit = 0;       // "units": "mm" or "m", required (a cloud file does not say its unit)
};

// One sensor source's options: a replay, the synthetic belt (kind "synthetic_belt"), the synthetic bin (kind
// "synthetic_bin") or a cloud replay (kind "cloud_folder").
using SensorConfig = std::variant<FolderReplayConfig, SyntheticBeltOptions, SyntheticBinOptions, CloudFolderConfig>;

// Parses `sensor` ({"kind": ..., options}; main --help lists the keys). InvalidArgument naming the key
// ("config: sensor.units: mm or m") on a bad kind, a wrong type or a value out of range. `base_dir` resolves the
// relative paths path, files, intrinsics, mesh and record_dir. Nothing is opened or created here.
absl::StatusOr<SensorConfig> ParseSensorConfig(const nlohmann::json& sensor, const std::string& base_dir);

}  // namespace binpick::cell
