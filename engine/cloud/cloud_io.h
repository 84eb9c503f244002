#pragma once
// Loads unorganized point clouds from PLY (ASCII or binary) and PCD files or in-memory bytes with PCL, converted
// once to metres, with unit normals when the file has normals (nx, ny, nz; non-unit normals are normalised).
// The cloud stays in the file's own frame (usually the sensor frame S). Stateless; thread-safe.

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"

namespace binpick {

enum class CloudFileFormat { kPly, kPcd };

struct CloudLoadLimits {
  int64_t max_bytes = 1ll << 30;      // larger inputs, or more declared point bytes in memory: ResourceExhausted
  int64_t max_points = 50'000'000;    // more points: ResourceExhausted
};

struct LoadedCloud {
  PointCloud cloud;                   // finite points only, metres; normals when the file had them
  int64_t file_points = 0;            // points (vertices) in the file
  int64_t dropped_non_finite = 0;     // points with a NaN/Inf coordinate, not kept
  int64_t dropped_bad_normals = 0;    // points kept, but with a zero/non-finite normal in the file (set to NaN)
  bool file_had_normals = false;
};

// Parses `data` (the bytes of a file of `format`) and scales coordinates by `metres_per_unit` (1e-3 for
// millimetres, 1.0 for metres). Faces in PLY files are ignored. Organized PCD files are flattened (NaNs dropped).
// InvalidArgument for empty, unparsable, truncated or point-free data, or a non-positive/non-finite
// metres_per_unit; ResourceExhausted beyond `limits`. The header's declared point count and sizes are checked
// against `limits` and the data's size before PCL allocates anything for them.
absl::StatusOr<LoadedCloud> LoadCloud(const std::string& data, CloudFileFormat format, double metres_per_unit,
                                      const CloudLoadLimits& limits = {});

// Same from a file; the format comes from the extension (.ply or .pcd, any case). NotFound when the file cannot be
// opened, InvalidArgument for an unknown extension.
absl::StatusOr<LoadedCloud> LoadCloudFile(const std::string& path, double metres_per_unit,
                                          const CloudLoadLimits& limits = {});

}  // namespace binpick
