#include "clients/cell/sensor_config.h"

#include "clients/cell/config_fields.h"
#include "engine/geometry/angles.h"

namespace binpick::cell {
namespace {

using Json = nlohmann::json;

absl::StatusOr<SensorConfig> ParseFolderReplay(const Json& sj, bool depth, const std::string& base_dir) {
  FolderReplayConfig folder;
  folder.depth = depth;
  const absl::Status read = FirstConfigError(
      {ReadConfigField(sj, "path", &folder.path, "sensor."),
       ReadConfigField(sj, "files", &folder.files, "sensor."),
       ReadConfigField(sj, "intrinsics", &folder.intrinsics, "sensor.")});
  if (!read.ok()) return read;
  if (folder.path.empty() == folder.files.empty()) {
    return ConfigError("sensor", "give exactly one of path (a folder) or files (a list)");
  }
  folder.path = ResolveConfigPath(base_dir, folder.path);
  for (std::string& file : folder.files) file = ResolveConfigPath(base_dir, file);
  folder.intrinsics = ResolveConfigPath(base_dir, folder.intrinsics);
  return folder;
}

absl::StatusOr<SensorConfig> ParseCloudFolder(const Json& sj, const std::string& base_dir) {
  CloudFolderConfig folder;
  std::string units;
  const absl::Status read = FirstConfigError({ReadConfigField(sj, "path", &folder.path, "sensor."),
                                              ReadConfigField(sj, "files", &folder.files, "sensor."),
                                              ReadConfigField(sj, "units", &units, "sensor.")});
  if (!read.ok()) return read;
  if (folder.path.empty() == folder.files.empty()) {
    return ConfigError("sensor", "give exactly one of path (a folder) or files (a list)");
  }
  if (units == "mm") folder.metres_per_unit = 1e-3;
  else if (units == "m") folder.metres_per_unit = 1.0;
  else return ConfigError("sensor.units", units.empty() ? "is required: mm or m (the unit of the cloud files)" : "mm or m");
  folder.path = ResolveConfigPath(base_dir, folder.path);
  for (std::string& file : folder.files) file = ResolveConfigPath(base_dir, file);
  return folder;
}

// The bin's geometry: inner size and pose (the remaining keys of ParseSyntheticBin).
absl::Status ParseBinGeometry(const Json& sj, const std::vector<double>& inner, SyntheticBinOptions* o) {
  if (inner.size() != 3 || !(inner[0] > 0 && inner[1] > 0 && inner[2] > 0)) {
    return ConfigError("sensor.bin_inner_size_m", "needs 3 numbers > 0 (x, y, wall height in metres)");
  }
  o->bin_inner_size_m = Eigen::Vector3d(inner[0], inner[1], inner[2]);
  if (sj.contains("X_WB")) {
    absl::StatusOr<Eigen::Isometry3d> X_WB = ConfigPose(sj.at("X_WB"), "sensor.X_WB");
    if (!X_WB.ok()) return X_WB.status();
    o->X_WB = *X_WB;
  }
  return absl::OkStatus();
}

// "sensor.gripper": the physical grasp rule's gripper (engine/sim/simulated_grasp.h; defaults: the demo grippers).
absl::StatusOr<SimulatedGripper> ParseSimulatedGripper(const Json& gj) {
  SimulatedGripper g;
  std::string kind;
  const absl::Status read = FirstConfigError(
      {ReadConfigField(gj, "kind", &kind, "sensor.gripper."),
       ReadConfigField(gj, "cup_diameter_m", &g.cup_diameter_m, "sensor.gripper."),
       ReadConfigField(gj, "lip_z_T_m", &g.lip_z_T_m, "sensor.gripper."),
       ReadConfigField(gj, "seal_tolerance_m", &g.seal_tolerance_m, "sensor.gripper."),
       ReadConfigField(gj, "half_opening_m", &g.half_opening_m, "sensor.gripper."),
       ReadConfigField(gj, "finger_half_width_m", &g.finger_half_width_m, "sensor.gripper."),
       ReadConfigField(gj, "finger_z_min_m", &g.finger_z_min_m, "sensor.gripper."),
       ReadConfigField(gj, "finger_z_max_m", &g.finger_z_max_m, "sensor.gripper."),
       ReadConfigField(gj, "finger_thickness_m", &g.finger_thickness_m, "sensor.gripper.")});
  if (!read.ok()) return read;
  if (kind == "vacuum") g.kind = SimulatedGripper::Kind::kVacuum;
  else if (kind == "parallel") g.kind = SimulatedGripper::Kind::kParallel;
  else return ConfigError("sensor.gripper.kind", "parallel or vacuum");
  if (!(g.cup_diameter_m > 0 && g.seal_tolerance_m >= 0 && g.half_opening_m > 0 && g.finger_half_width_m >= 0 &&
        g.finger_z_max_m > g.finger_z_min_m && g.finger_thickness_m > 0)) {
    return ConfigError("sensor.gripper", "needs sizes > 0 and finger_z_max_m > finger_z_min_m");
  }
  return g;
}

absl::StatusOr<SensorConfig> ParseSyntheticBin(const Json& sj, const std::string& base_dir) {
  SyntheticBinOptions o;
  std::string units = "mm";
  int seed = static_cast<int>(o.seed);
  std::vector<double> inner = {o.bin_inner_size_m.x(), o.bin_inner_size_m.y(), o.bin_inner_size_m.z()};
  double settle_tilt_deg = o.settle_tilt_max_rad * 180.0 / kPi;
  const absl::Status read = FirstConfigError(
      {ReadConfigField(sj, "mesh", &o.mesh_path, "sensor."),
       ReadConfigField(sj, "units", &units, "sensor."),
       ReadConfigField(sj, "settle_tilt_deg", &settle_tilt_deg, "sensor."),
       ReadConfigField(sj, "parts", &o.parts, "sensor."),
       ReadConfigField(sj, "seed", &seed, "sensor."),
       ReadConfigField(sj, "grasp_tolerance_m", &o.grasp_tolerance_m, "sensor."),
       ReadConfigField(sj, "bin_inner_size_m", &inner, "sensor."),
       ReadConfigField(sj, "bin_wall_thickness_m", &o.bin_wall_thickness_m, "sensor."),
       ReadConfigField(sj, "record_dir", &o.record_dir, "sensor."),
       ReadConfigField(sj, "resettle", &o.resettle, "sensor.")});
  if (!read.ok()) return read;
  o.mesh_path = ResolveConfigPath(base_dir, o.mesh_path);
  o.record_dir = ResolveConfigPath(base_dir, o.record_dir);
  if (o.mesh_path.empty()) return ConfigError("sensor.mesh", "is required (the part mesh the bin is filled with)");
  if (sj.contains("X_ES")) {  // eye-in-hand: the sensor on the simulated robot's flange
    absl::StatusOr<Eigen::Isometry3d> X_ES = ConfigPose(sj.at("X_ES"), "sensor.X_ES");
    if (!X_ES.ok()) return X_ES.status();
    o.X_ES = *X_ES;
  }
  if (!(settle_tilt_deg <= 90.0)) {
    return ConfigError("sensor.settle_tilt_deg", "<= 90 (negative: unsettled, random drops)");
  }
  o.settle_tilt_max_rad = settle_tilt_deg * kPi / 180.0;
  if (units == "mm") o.metres_per_unit = 1e-3;
  else if (units == "m") o.metres_per_unit = 1.0;
  else return ConfigError("sensor.units", "mm or m");
  if (absl::Status s = ParseBinGeometry(sj, inner, &o); !s.ok()) return s;
  o.seed = static_cast<uint32_t>(seed);
  if (o.parts < 0) return ConfigError("sensor.parts", "must be >= 0");
  if (!(o.grasp_tolerance_m >= 0)) return ConfigError("sensor.grasp_tolerance_m", "must be >= 0");
  if (sj.contains("gripper")) {
    absl::StatusOr<SimulatedGripper> gripper = ParseSimulatedGripper(sj.at("gripper"));
    if (!gripper.ok()) return gripper.status();
    o.gripper = *gripper;
  }
  return o;
}

absl::StatusOr<SensorConfig> ParseSyntheticBelt(const Json& sj) {
  SyntheticBeltOptions o;
  std::string time = "day";
  int seed = static_cast<int>(o.seed);
  const absl::Status read = FirstConfigError(
      {ReadConfigField(sj, "shape", &o.shape, "sensor."),
       ReadConfigField(sj, "parts", &o.total_parts, "sensor."),
       ReadConfigField(sj, "max_on_belt", &o.max_on_belt, "sensor."),
       ReadConfigField(sj, "lamps", &o.lamps, "sensor."),
       ReadConfigField(sj, "time", &time, "sensor."),
       ReadConfigField(sj, "seed", &seed, "sensor.")});
  if (!read.ok()) return read;
  o.seed = static_cast<uint32_t>(seed);
  if (time == "day") o.time_of_day = TimeOfDay::kDay;
  else if (time == "noon") o.time_of_day = TimeOfDay::kNoon;
  else if (time == "night") o.time_of_day = TimeOfDay::kNight;
  else return ConfigError("sensor.time", "day, noon or night");
  if (o.total_parts < 0) return ConfigError("sensor.parts", "must be >= 0");
  if (o.max_on_belt < 1) return ConfigError("sensor.max_on_belt", "must be >= 1");
  if (o.lamps < 1 || o.lamps > 4) return ConfigError("sensor.lamps", "must be 1 to 4");
  return o;
}

}  // namespace

absl::StatusOr<SensorConfig> ParseSensorConfig(const Json& sensor, const std::string& base_dir) {
  std::string kind;
  if (absl::Status s = ReadConfigField(sensor, "kind", &kind, "sensor."); !s.ok()) return s;
  if (kind == "folder" || kind == "depth_folder") return ParseFolderReplay(sensor, kind == "depth_folder", base_dir);
  if (kind == "synthetic_bin") return ParseSyntheticBin(sensor, base_dir);
  if (kind == "synthetic_belt") return ParseSyntheticBelt(sensor);
  if (kind == "cloud_folder") return ParseCloudFolder(sensor, base_dir);
  return ConfigError("sensor.kind", "folder, depth_folder, cloud_folder, synthetic_belt or synthetic_bin");
}

}  // namespace binpick::cell
