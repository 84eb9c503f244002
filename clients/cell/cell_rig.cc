#include "clients/cell/cell_rig.h"

#include <filesystem>
#include <system_error>
#include <utility>

#include "clients/cell/cloud_folder_source.h"
#include "clients/cell/config_fields.h"

namespace binpick::cell {
namespace {

absl::Status OpenReplay(const FolderReplayConfig& folder, CellRig* rig) {
  absl::StatusOr<std::unique_ptr<FolderReplaySource>> source =
      folder.files.empty() ? FolderReplaySource::Open(folder.path, folder.depth, folder.intrinsics)
                           : FolderReplaySource::OpenFiles(folder.files, folder.depth, folder.intrinsics);
  if (!source.ok()) return source.status();
  rig->sensor = std::move(*source);
  return absl::OkStatus();
}

absl::Status OpenCloudFolder(const CloudFolderConfig& folder, CellRig* rig) {
  absl::StatusOr<std::unique_ptr<CloudFolderSource>> source =
      folder.files.empty() ? CloudFolderSource::Open(folder.path, folder.metres_per_unit)
                           : CloudFolderSource::OpenFiles(folder.files, folder.metres_per_unit);
  if (!source.ok()) return source.status();
  rig->sensor = std::move(*source);
  return absl::OkStatus();
}

// A synthetic source made from its options; `view` keeps a typed pointer to it for the simulated robot's world.
template <typename Source, typename Options>
absl::Status OpenSynthetic(const Options& options, Source** view, CellRig* rig) {
  absl::StatusOr<std::unique_ptr<Source>> source = Source::Create(options);
  if (!source.ok()) return source.status();
  *view = source->get();
  rig->sensor = std::move(*source);
  return absl::OkStatus();
}

absl::Status OpenSyntheticBin(const SyntheticBinOptions& options, CellRig* rig) {
  if (!options.record_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.record_dir, ec);
    if (ec) return ConfigError("sensor.record_dir", "cannot be created: " + ec.message());
  }
  return OpenSynthetic(options, &rig->bin, rig);
}

absl::Status OpenSensor(const SensorConfig& sensor, CellRig* rig) {
  if (const auto* folder = std::get_if<FolderReplayConfig>(&sensor)) return OpenReplay(*folder, rig);
  if (const auto* bin = std::get_if<SyntheticBinOptions>(&sensor)) return OpenSyntheticBin(*bin, rig);
  if (const auto* clouds = std::get_if<CloudFolderConfig>(&sensor)) return OpenCloudFolder(*clouds, rig);
  return OpenSynthetic(std::get<SyntheticBeltOptions>(sensor), &rig->belt, rig);
}

// The simulated robot, its gripper acting on the synthetic belt or bin when the rig has one.
std::unique_ptr<SimulatedRobot> MakeSimulatedRobot(const SimulatedRobotOptions& options, const CellRig& rig) {
  auto robot = std::make_unique<SimulatedRobot>(options);
  if (SyntheticBeltSource* belt = rig.belt; belt != nullptr) {
    robot->SetWorld([belt](const Eigen::Isometry3d& X_WT) { return belt->TryGrasp(X_WT); },
                    [belt](const Eigen::Isometry3d& X_WT) { belt->Release(X_WT); });
  } else if (SyntheticBinSource* bin = rig.bin; bin != nullptr) {
    robot->SetWorld([bin](const Eigen::Isometry3d& X_WT) { return bin->TryGrasp(X_WT); },
                    [bin](const Eigen::Isometry3d& X_WT) { bin->Release(X_WT); });
    // Eye-in-hand: the bin's sensor rides on this robot's flange.
    SimulatedRobot* flange = robot.get();
    bin->SetFlange([flange] { return flange->FlangePoseAtCapture(); });
  }
  return robot;
}

void MakeRobot(const RobotConfig& robot, CellRig* rig) {
  if (const auto* simulated = std::get_if<SimulatedRobotOptions>(&robot)) {
    std::unique_ptr<SimulatedRobot> driver = MakeSimulatedRobot(*simulated, *rig);
    rig->simulated = driver.get();
    rig->robot = std::move(driver);
  } else if (const auto* ur = std::get_if<UrScriptDriverOptions>(&robot)) {
    rig->robot = std::make_unique<UrScriptDriver>(*ur);
  } else {
    rig->robot = std::make_unique<TcpLineDriver>(std::get<TcpLineDriverOptions>(robot));
  }
}

}  // namespace

absl::StatusOr<CellRig> BuildCellRig(const CellConfig& config) {
  CellRig rig;
  if (absl::Status s = OpenSensor(config.sensor, &rig); !s.ok()) return s;
  MakeRobot(config.robot, &rig);
  return rig;
}

}  // namespace binpick::cell
