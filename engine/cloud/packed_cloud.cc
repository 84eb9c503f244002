#include "engine/cloud/packed_cloud.h"

#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/common/image_header.h"

namespace binpick {
namespace {

// Record i of packed little-endian float32 xyz (x86/ARM hosts are little-endian: the wire order).
Eigen::Vector3f Record(const std::string& bytes, size_t i) {
  float v[3];
  std::memcpy(v, bytes.data() + 12 * i, 12);
  return Eigen::Vector3f(v[0], v[1], v[2]);
}

}  // namespace

absl::StatusOr<PointCloud> UnpackXyzCloud(const std::string& points_xyz_f32, const std::string& normals_xyz_f32,
                                          double metres_per_unit, int width_px, int height_px, int64_t max_points) {
  if (points_xyz_f32.empty()) return absl::InvalidArgumentError("cloud has no points");
  if (points_xyz_f32.size() % 12 != 0) {
    return absl::InvalidArgumentError(absl::StrCat("cloud points_xyz_f32 has ", points_xyz_f32.size(),
                                                   " bytes, not a multiple of 12 (3 float32 a point)"));
  }
  const int64_t n = static_cast<int64_t>(points_xyz_f32.size() / 12);
  if (n > max_points) {
    return absl::ResourceExhaustedError(absl::StrCat("cloud has ", n, " points; the limit is ", max_points));
  }
  if (!normals_xyz_f32.empty() && normals_xyz_f32.size() != points_xyz_f32.size()) {
    return absl::InvalidArgumentError("cloud normals_xyz_f32 must hold one normal per point");
  }
  if (!(metres_per_unit > 0) || !std::isfinite(metres_per_unit)) {
    return absl::InvalidArgumentError("cloud unit must be set (METRE or MILLIMETRE ...)");
  }
  const bool organized = width_px > 0 || height_px > 0;
  if (organized && static_cast<int64_t>(width_px) * height_px != n) {
    return absl::InvalidArgumentError(absl::StrCat("organized cloud of ", width_px, " x ", height_px, " needs ",
                                                   static_cast<int64_t>(width_px) * height_px, " points, got ", n));
  }
  // Read in place: the only allocation is the cloud itself, n points (n <= max_points checked above).
  const bool has_normals = !normals_xyz_f32.empty();
  PointCloud cloud;
  cloud.points.reserve(static_cast<size_t>(n));
  if (has_normals) cloud.normals.reserve(static_cast<size_t>(n));
  const float scale = static_cast<float>(metres_per_unit);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
    const Eigen::Vector3f point = Record(points_xyz_f32, i);
    const bool finite = point.allFinite();
    if (!finite && !organized) continue;
    cloud.points.push_back(finite ? Eigen::Vector3f(scale * point) : Eigen::Vector3f(nan, nan, nan));
    if (has_normals) {
      // In double: in float, the squares of tiny components lose their precision (or vanish) and those of huge
      // ones overflow, so normal / norm was not of unit length.
      const Eigen::Vector3d normal = Record(normals_xyz_f32, i).cast<double>();
      const double norm = normal.norm();
      cloud.normals.push_back(std::isfinite(norm) && norm > 0 ? Eigen::Vector3f((normal / norm).cast<float>())
                                                             : Eigen::Vector3f(nan, nan, nan));
    }
  }
  if (organized) {
    cloud.width = width_px;
    cloud.height = height_px;
  }
  int64_t finite_points = 0;
  for (const auto& p : cloud.points) finite_points += p.allFinite() ? 1 : 0;
  if (finite_points == 0) return absl::InvalidArgumentError("cloud has no finite point");
  return cloud;
}

std::string PackXyz(const std::vector<Eigen::Vector3f>& points) {
  std::string bytes(points.size() * 12, '\0');
  for (size_t i = 0; i < points.size(); ++i) std::memcpy(bytes.data() + 12 * i, points[i].data(), 12);
  return bytes;
}

absl::StatusOr<cv::Mat> DecodeDepthImage16(const std::string& bytes, bool raw_uint16, int width_px, int height_px,
                                           int64_t max_pixels) {
  if (bytes.empty()) return absl::InvalidArgumentError("depth image data is empty");
  if (raw_uint16) {
    if (width_px <= 0 || height_px <= 0) {
      return absl::InvalidArgumentError("a raw depth image needs width_px and height_px > 0");
    }
    if (static_cast<int64_t>(width_px) * height_px > max_pixels) {
      return absl::ResourceExhaustedError(absl::StrCat("raw depth image of ", width_px, " x ", height_px,
                                                       " px has more than the limit of ", max_pixels, " pixels"));
    }
    if (static_cast<int64_t>(bytes.size()) != 2ll * width_px * height_px) {
      return absl::InvalidArgumentError(absl::StrCat("raw depth image of ", width_px, " x ", height_px, " needs ",
                                                     2ll * width_px * height_px, " bytes, got ", bytes.size()));
    }
    cv::Mat depth(height_px, width_px, CV_16UC1);
    std::memcpy(depth.data, bytes.data(), bytes.size());
    return depth;
  }
  // Everything cv::imdecode would allocate or refuse later is checked on the PNG header first: a 2 MB PNG can
  // declare 32768 x 32768 pixels (2 GiB decoded, 12 GiB more as a cloud).
  if (!HasPngSignature(bytes)) return absl::InvalidArgumentError("depth image is corrupt or not a PNG");
  absl::StatusOr<ImageHeader> header = ReadImageHeader(bytes);
  if (!header.ok()) return absl::InvalidArgumentError(absl::StrCat("depth image: ", header.status().message()));
  if (absl::Status s = CheckImagePixels(*header, max_pixels, "depth image"); !s.ok()) return s;
  if (header->bit_depth != 16) return absl::InvalidArgumentError("depth image must be a 16-bit single-channel PNG");
  if ((width_px > 0 && header->width_px != width_px) || (height_px > 0 && header->height_px != height_px)) {
    return absl::InvalidArgumentError(absl::StrCat("depth image is ", header->width_px, " x ", header->height_px,
                                                   " but width_px/height_px say ", width_px, " x ", height_px));
  }
  cv::Mat depth;
  try {
    depth = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
                         cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("depth image cannot be decoded: ", e.what()));
  }
  if (depth.empty()) return absl::InvalidArgumentError("depth image is corrupt or not a PNG");
  if (depth.type() != CV_16UC1) {
    return absl::InvalidArgumentError("depth image must be a 16-bit single-channel PNG");
  }
  if ((width_px > 0 && depth.cols != width_px) || (height_px > 0 && depth.rows != height_px)) {
    return absl::InvalidArgumentError(absl::StrCat("depth image is ", depth.cols, " x ", depth.rows,
                                                   " but width_px/height_px say ", width_px, " x ", height_px));
  }
  return depth;
}

}  // namespace binpick
