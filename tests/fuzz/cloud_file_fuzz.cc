// Fuzz target: the PLY and PCD cloud readers (LoadCloud, which the CLI uses for files). Input: format byte (even
// PLY, odd PCD), then the file. Limits 64 Ki points, 4 MiB (the defaults are 50 M points, 1 GiB).
#include <cmath>

#include "engine/cloud/cloud_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using binpick::fuzz::Require;
  binpick::fuzz::FuzzInput input(data, size);
  const auto format = (input.Byte() & 1) == 0 ? binpick::CloudFileFormat::kPly : binpick::CloudFileFormat::kPcd;
  binpick::CloudLoadLimits limits;
  limits.max_points = 1 << 16;
  limits.max_bytes = 4 << 20;
  absl::StatusOr<binpick::LoadedCloud> loaded = binpick::LoadCloud(input.Rest(), format, 1e-3, limits);
  if (!loaded.ok()) return 0;
  Require(loaded->file_points <= limits.max_points);
  Require(static_cast<int64_t>(loaded->cloud.points.size()) <= loaded->file_points);
  Require(loaded->cloud.normals.empty() || loaded->cloud.normals.size() == loaded->cloud.points.size());
  for (const auto& p : loaded->cloud.points) Require(p.allFinite());
  return 0;
}
