#pragma once
// The API's wire forms of 3D data: packed little-endian float32 xyz clouds and 16-bit depth images.
// Stateless; thread-safe.

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/common/image_header.h"
#include "engine/cloud/point_cloud.h"

namespace binpick {

// Unpacks 12-byte xyz float32 records (scaled by metres_per_unit) and optional normals packed the same way.
// width/height > 0 make an organized cloud (NaN points kept); otherwise non-finite points are dropped.
// InvalidArgument for empty data, a size not a multiple of 12, normals of another count, a bad organized size,
// no finite point; ResourceExhausted above max_points (counted from the byte size before anything is allocated).
absl::StatusOr<PointCloud> UnpackXyzCloud(const std::string& points_xyz_f32, const std::string& normals_xyz_f32,
                                          double metres_per_unit, int width_px = 0, int height_px = 0,
                                          int64_t max_points = 20'000'000);

// Packs points (metres) as little-endian float32 xyz.
std::string PackXyz(const std::vector<Eigen::Vector3f>& points);

// A 16-bit depth image from PNG bytes (raw_uint16 false) or raw little-endian uint16 (width * height * 2 bytes).
// width_px/height_px > 0 must match a PNG's size. InvalidArgument for empty, corrupt, non-PNG, 8-bit or wrongly
// sized data; ResourceExhausted beyond max_pixels, refused from the PNG header before anything is decoded.
absl::StatusOr<cv::Mat> DecodeDepthImage16(const std::string& bytes, bool raw_uint16, int width_px, int height_px,
                                           int64_t max_pixels = kDefaultMaxImagePixels);

}  // namespace binpick
