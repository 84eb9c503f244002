#pragma once
// Recorded point clouds replayed in order (sensor kind "cloud_folder"): the *.ply / *.pcd files of a folder in name
// order, or a given list, read with the engine's bounded PLY/PCD loader (engine/cloud/cloud_io.h) in the unit the
// configuration declares and sent to PlanPicks as packed clouds in metres. A file may have a sidecar with the sensor
// pose at capture, same name with extension .json: {"X_WS": {"position_m": [x, y, z], "quaternion_wxyz": [w, x, y,
// z]}}; such a cloud is put into world here (p_W = X_WS * p_S) and sent with in_world set and the sensor origin
// (the server maps it back to S with the cell's calibration); without one the cloud goes in S. Not thread-safe;
// one loop owns a source.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "clients/cell/sensor_source.h"
#include "engine/cloud/cloud_io.h"

namespace binpick::cell {

class CloudFolderSource : public SensorSource {
 public:
  // NotFound when the folder does not exist, InvalidArgument when it holds no .ply/.pcd file or metres_per_unit is
  // not > 0.
  static absl::StatusOr<std::unique_ptr<CloudFolderSource>> Open(const std::string& folder, double metres_per_unit,
                                                                 const CloudLoadLimits& limits = DefaultLimits());
  // NotFound for a listed file that does not exist, InvalidArgument for an empty list or a file that is not .ply/.pcd.
  static absl::StatusOr<std::unique_ptr<CloudFolderSource>> OpenFiles(const std::vector<std::string>& files,
                                                                      double metres_per_unit,
                                                                      const CloudLoadLimits& limits = DefaultLimits());
  // The next cloud; an unreadable, malformed or oversized file or sidecar is an error naming it.
  absl::StatusOr<std::optional<SensorFrame>> Next() override;
  std::string Describe() const override;
  const std::vector<std::string>& files() const { return files_; }

  // At most 20 million points (what binpickd unpacks) and 1 GiB a file.
  static CloudLoadLimits DefaultLimits();

 private:
  CloudFolderSource(std::string folder, std::vector<std::string> files, double metres_per_unit,
                    const CloudLoadLimits& limits)
      : folder_(std::move(folder)), files_(std::move(files)), metres_per_unit_(metres_per_unit), limits_(limits) {}

  std::string folder_;
  std::vector<std::string> files_;
  double metres_per_unit_;
  CloudLoadLimits limits_;
  size_t next_ = 0;
};

}  // namespace binpick::cell
