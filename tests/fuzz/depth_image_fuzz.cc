// Fuzz target: PlanPicks.depth_image (DecodeDepthImage16, then ValidatePinholeCamera and DepthImageToCloud as the
// server calls them). Input: raw flag byte, width and height (uint16), fx fy cx cy (float32), a depth-scale pick,
// then the PNG or raw uint16 data. The pixel limit is 1 MP here (40 MP in the server) to keep the runs fast.
#include <cmath>

#include "engine/cloud/depth_image_cloud.h"
#include "engine/cloud/packed_cloud.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using binpick::fuzz::Require;
  binpick::fuzz::FuzzInput input(data, size);
  const bool raw = (input.Byte() & 1) != 0;
  const int width = input.Uint16(), height = input.Uint16();
  binpick::PinholeCamera camera;
  camera.fx_px = input.Float();
  camera.fy_px = input.Float();
  camera.cx_px = input.Float();
  camera.cy_px = input.Float();
  static const double kScales[] = {1e-3, 1e-4, 1.0, 0.0, -1e-3, std::nan("")};
  const double depth_scale_m = input.Pick(kScales);
  const std::string bytes = input.Rest();
  constexpr int64_t kMaxPixels = 1 << 20;
  absl::StatusOr<cv::Mat> depth = binpick::DecodeDepthImage16(bytes, raw, width, height, kMaxPixels);
  if (!depth.ok()) return 0;
  Require(depth->type() == CV_16UC1 && static_cast<int64_t>(depth->total()) <= kMaxPixels);
  Require((width == 0 || depth->cols == width) && (height == 0 || depth->rows == height));
  camera.width_px = depth->cols;
  camera.height_px = depth->rows;
  if (!binpick::ValidatePinholeCamera(camera).ok()) return 0;
  absl::StatusOr<binpick::PointCloud> cloud = binpick::DepthImageToCloud(*depth, depth_scale_m, camera);
  if (cloud.ok()) Require(cloud->points.size() == depth->total() && cloud->width == depth->cols);
  return 0;
}
