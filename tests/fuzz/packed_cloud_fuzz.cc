// Fuzz target: PlanPicks.cloud (UnpackXyzCloud). Input: flags byte (bit 0: the data holds normals after the points,
// bit 1: organized), width and height (uint16 each), a unit pick, then packed float32 xyz.
#include <cmath>

#include "engine/cloud/packed_cloud.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using binpick::fuzz::Require;
  binpick::fuzz::FuzzInput input(data, size);
  const uint8_t flags = input.Byte();
  const int width = input.Uint16(), height = input.Uint16();
  static const double kUnits[] = {1e-3, 1.0, 0.0254, 0.0, -1.0, std::nan(""), 1e30};
  const double metres_per_unit = input.Pick(kUnits);
  std::string points = input.Rest(), normals;
  if (flags & 1) {
    normals = points.substr(points.size() / 2);
    points.resize(points.size() / 2);
  }
  const bool organized = (flags & 2) != 0;
  constexpr int64_t kMaxPoints = 1 << 18;
  absl::StatusOr<binpick::PointCloud> cloud = binpick::UnpackXyzCloud(
      points, normals, metres_per_unit, organized ? width : 0, organized ? height : 0, kMaxPoints);
  if (!cloud.ok()) return 0;
  const size_t n = points.size() / 12;
  Require(n <= kMaxPoints && cloud->points.size() <= n);
  Require(cloud->normals.empty() || cloud->normals.size() == cloud->points.size());
  // Width and height 0 is how PlanPicks says unorganized, even with the organized flag.
  if (organized && (width > 0 || height > 0)) Require(cloud->points.size() == static_cast<size_t>(width) * height);
  for (const auto& normal : cloud->normals) Require(!normal.allFinite() || std::abs(normal.norm() - 1.0f) < 1e-3f);
  return 0;
}
