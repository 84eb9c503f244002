#include "engine/sim/depth_png_files.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_cat.h"

namespace binpick {

absl::StatusOr<std::string> EncodeDepthPng16(const cv::Mat& depth_m, double metres_per_unit) {
  if (depth_m.empty() || depth_m.type() != CV_32FC1) {
    return absl::InvalidArgumentError("depth PNG: the depth image must be a non-empty CV_32FC1 image in metres");
  }
  if (!std::isfinite(metres_per_unit) || metres_per_unit <= 0.0) {
    return absl::InvalidArgumentError("depth PNG: metres_per_unit must be positive and finite");
  }
  cv::Mat depth16(depth_m.size(), CV_16UC1, cv::Scalar(0));
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* in = depth_m.ptr<float>(v);
    uint16_t* out = depth16.ptr<uint16_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      if (!(in[u] > 0.0f)) continue;  // 0 / NaN = no return
      const double units = std::round(in[u] / metres_per_unit);
      if (!(units <= 65535.0)) {
        return absl::InvalidArgumentError(absl::StrCat("depth PNG: depth ", in[u], " m at (u=", u, ", v=", v,
                                                       ") exceeds 16 bits at ", metres_per_unit,
                                                       " m per unit; use a coarser scale"));
      }
      out[u] = static_cast<uint16_t>(std::max(1.0, units));
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", depth16, png)) return absl::InternalError("depth PNG: OpenCV could not encode the PNG");
  return std::string(png.begin(), png.end());
}

std::string DepthIntrinsicsJson(const PinholeCamera& camera, double metres_per_unit, const Eigen::Isometry3d& X_WS) {
  const Eigen::Quaterniond q(X_WS.linear());
  const Eigen::Quaterniond q_pos = q.w() < 0.0 ? Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z()) : q;
  const Eigen::Vector3d p = X_WS.translation();
  const nlohmann::ordered_json X_WS_json = {{"position_m", {p.x(), p.y(), p.z()}},
                                            {"quaternion_wxyz", {q_pos.w(), q_pos.x(), q_pos.y(), q_pos.z()}}};
  const nlohmann::ordered_json json = {{"width_px", camera.width_px}, {"height_px", camera.height_px},
                                       {"fx_px", camera.fx_px},       {"fy_px", camera.fy_px},
                                       {"cx_px", camera.cx_px},       {"cy_px", camera.cy_px},
                                       {"depth_scale_m", metres_per_unit}, {"X_WS", X_WS_json}};
  return json.dump(2) + "\n";
}

absl::Status WriteDepthPngWithIntrinsics(const SyntheticBinScene& scene, const std::string& png_path,
                                         double metres_per_unit) {
  absl::StatusOr<std::string> png = EncodeDepthPng16(scene.depth_m, metres_per_unit);
  if (!png.ok()) return png.status();
  const size_t slash = png_path.find_last_of('/');
  const size_t dot = png_path.find_last_of('.');
  const std::string json_path =
      (dot != std::string::npos && (slash == std::string::npos || dot > slash) ? png_path.substr(0, dot) : png_path) +
      ".json";
  for (const auto& [path, bytes] : {std::pair<std::string, std::string>{png_path, *png},
                                    {json_path, DepthIntrinsicsJson(scene.camera, metres_per_unit, scene.X_WS)}}) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  }
  return absl::OkStatus();
}

}  // namespace binpick
