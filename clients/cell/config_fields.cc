#include "clients/cell/config_fields.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>

namespace binpick::cell {
namespace {

using Json = nlohmann::json;

// Which JSON values a field of each C++ type takes, and how an error names that type.
bool Accepts(const Json& v, const int*) {
  if (v.is_number_unsigned()) return v.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<int>::max());
  return v.is_number_integer() && v.get<int64_t>() >= std::numeric_limits<int>::min() &&
         v.get<int64_t>() <= std::numeric_limits<int>::max();
}
bool Accepts(const Json& v, const double*) { return v.is_number(); }
bool Accepts(const Json& v, const bool*) { return v.is_boolean(); }
bool Accepts(const Json& v, const std::string*) { return v.is_string(); }
template <typename T>
bool Accepts(const Json& v, const std::vector<T>*) {
  const auto accepted = [](const Json& element) { return Accepts(element, static_cast<const T*>(nullptr)); };
  return v.is_array() && std::all_of(v.begin(), v.end(), accepted);
}

const char* Expected(const int*) { return "an integer"; }
const char* Expected(const double*) { return "a number"; }
const char* Expected(const bool*) { return "true or false"; }
const char* Expected(const std::string*) { return "a string"; }
const char* Expected(const std::vector<int>*) { return "a list of integers"; }
const char* Expected(const std::vector<double>*) { return "a list of numbers"; }
const char* Expected(const std::vector<std::string>*) { return "a list of strings"; }

template <typename T>
absl::Status ReadTyped(const Json& object, const std::string& key, T* value, const std::string& prefix) {
  if (!object.is_object() || !object.contains(key)) return absl::OkStatus();
  const Json& field = object.at(key);
  if (!Accepts(field, value)) return ConfigError(prefix + key, std::string("must be ") + Expected(value));
  *value = field.get<T>();
  return absl::OkStatus();
}

// The JSON array `numbers` of exactly `n` numbers, or nullopt.
std::optional<std::vector<double>> Numbers(const Json& numbers, size_t n) {
  if (!numbers.is_array() || numbers.size() != n) return std::nullopt;
  std::vector<double> values;
  for (const Json& v : numbers) {
    if (!v.is_number()) return std::nullopt;
    values.push_back(v.get<double>());
  }
  return values;
}

}  // namespace

absl::Status ConfigError(const std::string& key, const std::string& what) {
  return absl::InvalidArgumentError("config: " + key + ": " + what);
}

absl::Status ReadConfigField(const Json& object, const std::string& key, int* value, const std::string& prefix) {
  return ReadTyped(object, key, value, prefix);
}
absl::Status ReadConfigField(const Json& object, const std::string& key, double* value, const std::string& prefix) {
  return ReadTyped(object, key, value, prefix);
}
absl::Status ReadConfigField(const Json& object, const std::string& key, bool* value, const std::string& prefix) {
  return ReadTyped(object, key, value, prefix);
}
absl::Status ReadConfigField(const Json& object, const std::string& key, std::string* value,
                             const std::string& prefix) {
  return ReadTyped(object, key, value, prefix);
}
absl::Status ReadConfigField(const Json& object, const std::string& key, std::vector<int>* value,
                             const std::string& prefix) {
  return ReadTyped(object, key, value, prefix);
}
absl::Status ReadConfigField(const Json& object, const std::string& key, std::vector<double>* value,
                             const std::string& prefix) {
  return ReadTyped(object, key, value, prefix);
}
absl::Status ReadConfigField(const Json& object, const std::string& key, std::vector<std::string>* value,
                             const std::string& prefix) {
  return ReadTyped(object, key, value, prefix);
}

absl::Status FirstConfigError(std::initializer_list<absl::Status> reads) {
  for (const absl::Status& s : reads) {
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::StatusOr<Eigen::Isometry3d> ConfigPose(const Json& pose, const std::string& key) {
  if (!pose.is_object() || !pose.contains("position_m")) {
    return ConfigError(key, "must be {\"position_m\":[x,y,z],\"quaternion_wxyz\":[w,x,y,z]}");
  }
  const std::optional<std::vector<double>> p = Numbers(pose.at("position_m"), 3);
  if (!p) return ConfigError(key + ".position_m", "needs 3 numbers");
  Eigen::Isometry3d X_AB = Eigen::Isometry3d::Identity();
  X_AB.translation() = Eigen::Vector3d((*p)[0], (*p)[1], (*p)[2]);
  if (pose.contains("quaternion_wxyz")) {
    const std::optional<std::vector<double>> q = Numbers(pose.at("quaternion_wxyz"), 4);
    if (!q) return ConfigError(key + ".quaternion_wxyz", "needs 4 numbers");
    const Eigen::Quaterniond q_AB((*q)[0], (*q)[1], (*q)[2], (*q)[3]);
    if (std::abs(q_AB.norm() - 1.0) > 1e-3) return ConfigError(key + ".quaternion_wxyz", "must have norm 1");
    X_AB.linear() = q_AB.normalized().toRotationMatrix();
  }
  return X_AB;
}

std::string ResolveConfigPath(const std::string& base_dir, const std::string& path) {
  if (path.empty() || std::filesystem::path(path).is_absolute() || base_dir.empty()) return path;
  return (std::filesystem::path(base_dir) / path).string();
}

}  // namespace binpick::cell
