#include "clients/cell/cloud_folder_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cell/config_fields.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/common/file_contents.h"

namespace binpick::cell {
namespace fs = std::filesystem;

namespace {

bool IsCloudFile(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".ply" || ext == ".pcd";
}

absl::Status CheckScale(double metres_per_unit) {
  if (metres_per_unit > 0 && std::isfinite(metres_per_unit)) return absl::OkStatus();
  return absl::InvalidArgumentError("cloud folder: the units must be declared (mm or m)");
}

// The sensor pose at capture from the sidecar beside `cloud_path`, nullopt when there is none.
absl::StatusOr<std::optional<Eigen::Isometry3d>> SidecarSensorPose(const std::string& cloud_path) {
  const std::string sidecar = fs::path(cloud_path).replace_extension(".json").string();
  std::error_code ec;
  if (!fs::is_regular_file(sidecar, ec)) return std::optional<Eigen::Isometry3d>();
  if (fs::file_size(sidecar, ec) > (1u << 20)) return absl::InvalidArgumentError(sidecar + " is larger than 1 MiB");
  const absl::StatusOr<std::string> text = ReadFileContents(sidecar);
  if (!text.ok()) return absl::NotFoundError("cannot read sensor pose " + sidecar);
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("X_WS")) {
    return absl::InvalidArgumentError(sidecar + ": expected {\"X_WS\": {\"position_m\": [x, y, z], "
                                      "\"quaternion_wxyz\": [w, x, y, z]}} (the sensor pose at capture)");
  }
  absl::StatusOr<Eigen::Isometry3d> X_WS = ConfigPose(j.at("X_WS"), sidecar + ": X_WS");
  if (!X_WS.ok()) return X_WS.status();
  return std::optional<Eigen::Isometry3d>(*X_WS);
}

}  // namespace

CloudLoadLimits CloudFolderSource::DefaultLimits() {
  CloudLoadLimits limits;
  limits.max_points = 20'000'000;
  return limits;
}

absl::StatusOr<std::unique_ptr<CloudFolderSource>> CloudFolderSource::Open(const std::string& folder,
                                                                          double metres_per_unit,
                                                                          const CloudLoadLimits& limits) {
  if (absl::Status s = CheckScale(metres_per_unit); !s.ok()) return s;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return absl::NotFoundError("cloud folder " + folder + " does not exist");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec) && IsCloudFile(entry.path())) files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) return absl::InvalidArgumentError("cloud folder " + folder + " holds no .ply/.pcd cloud");
  return std::unique_ptr<CloudFolderSource>(new CloudFolderSource(folder, std::move(files), metres_per_unit, limits));
}

absl::StatusOr<std::unique_ptr<CloudFolderSource>> CloudFolderSource::OpenFiles(const std::vector<std::string>& files,
                                                                               double metres_per_unit,
                                                                               const CloudLoadLimits& limits) {
  if (absl::Status s = CheckScale(metres_per_unit); !s.ok()) return s;
  if (files.empty()) return absl::InvalidArgumentError("cloud folder: the file list is empty");
  std::error_code ec;
  for (const std::string& f : files) {
    if (!fs::is_regular_file(f, ec)) return absl::NotFoundError("cloud file " + f + " does not exist");
    if (!IsCloudFile(f)) return absl::InvalidArgumentError("cloud file " + f + " is not .ply or .pcd");
  }
  return std::unique_ptr<CloudFolderSource>(new CloudFolderSource("", files, metres_per_unit, limits));
}

absl::StatusOr<std::optional<SensorFrame>> CloudFolderSource::Next() {
  if (next_ >= files_.size()) return std::optional<SensorFrame>();
  const std::string& path = files_[next_++];
  absl::StatusOr<LoadedCloud> loaded = LoadCloudFile(path, metres_per_unit_, limits_);
  if (!loaded.ok()) return absl::Status(loaded.status().code(), absl::StrCat(path, ": ", loaded.status().message()));
  absl::StatusOr<std::optional<Eigen::Isometry3d>> X_WS = SidecarSensorPose(path);
  if (!X_WS.ok()) return X_WS.status();
  SensorFrame frame;
  frame.cloud = true;
  frame.label = fs::path(path).filename().string();
  const PointCloud cloud = *X_WS ? TransformCloud(loaded->cloud, **X_WS) : std::move(loaded->cloud);
  frame.data = PackXyz(cloud.points);
  if (cloud.has_normals()) frame.normals_xyz_f32 = PackXyz(cloud.normals);
  if (*X_WS) {
    frame.in_world = true;
    frame.p_WS_m = (*X_WS)->translation();
  }
  return std::optional<SensorFrame>(std::move(frame));
}

std::string CloudFolderSource::Describe() const {
  const std::string units = metres_per_unit_ == 1.0    ? "m"
                            : metres_per_unit_ == 1e-3 ? "mm"
                                                       : absl::StrCat(metres_per_unit_, " m a unit");
  const std::string what = absl::StrCat("replay of ", files_.size(), " point clouds (", units, ")");
  return folder_.empty() ? what + " (file list)" : absl::StrCat(what, " in ", folder_);
}

}  // namespace binpick::cell
