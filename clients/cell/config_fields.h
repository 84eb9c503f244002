#pragma once
// Typed reads of the fields of binpick-cell's JSON configuration, with errors that name the key as the file spells
// it ("config: sensor.seed: must be an integer"). Used by the cell, sensor and robot config parsers. Stateless.

#include <initializer_list>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace binpick::cell {

// InvalidArgument "config: <key>: <what>"; `key` is the full dotted key ("robot.port").
absl::Status ConfigError(const std::string& key, const std::string& what);

// Reads the optional field `key` of the JSON object `object` into `value`; an absent key leaves `value` as it is.
// The value must have the field's type exactly (no 1.5 or true for an integer); otherwise InvalidArgument naming
// `prefix` + `key` ("sensor." + "seed") and the type expected.
absl::Status ReadConfigField(const nlohmann::json& object, const std::string& key, int* value,
                             const std::string& prefix = "");
absl::Status ReadConfigField(const nlohmann::json& object, const std::string& key, double* value,
                             const std::string& prefix = "");
absl::Status ReadConfigField(const nlohmann::json& object, const std::string& key, bool* value,
                             const std::string& prefix = "");
absl::Status ReadConfigField(const nlohmann::json& object, const std::string& key, std::string* value,
                             const std::string& prefix = "");
absl::Status ReadConfigField(const nlohmann::json& object, const std::string& key, std::vector<int>* value,
                             const std::string& prefix = "");
absl::Status ReadConfigField(const nlohmann::json& object, const std::string& key, std::vector<double>* value,
                             const std::string& prefix = "");
absl::Status ReadConfigField(const nlohmann::json& object, const std::string& key, std::vector<std::string>* value,
                             const std::string& prefix = "");

// The first error among `reads` (field reads, all evaluated already), or OK.
absl::Status FirstConfigError(std::initializer_list<absl::Status> reads);

// A pose {"position_m":[x,y,z],"quaternion_wxyz":[w,x,y,z]} (quaternion optional: identity rotation; when given
// its norm must be 1 within 1e-3) as the isometry X_AB it states; `key` names the field in errors.
absl::StatusOr<Eigen::Isometry3d> ConfigPose(const nlohmann::json& pose, const std::string& key);

// `path` relative to the configuration file's folder `base_dir`; absolute or empty paths (and an empty
// `base_dir`) are returned as they are.
std::string ResolveConfigPath(const std::string& base_dir, const std::string& path);

}  // namespace binpick::cell
