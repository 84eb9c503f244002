#pragma once
// Depth images as files: a 16-bit PNG (depth in fixed steps) and, beside it, its intrinsics sidecar as JSON with
// the sensor pose X_WS (W world, S sensor), the pair `binpick pick --depth --intrinsics` and the cell's depth
// folder source read. Free functions; thread-safe (distinct paths).

#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/sim/synthetic_bin.h"

namespace binpick {

// Encodes depth_m as a 16-bit PNG (value = round(z / metres_per_unit), 0 = no return; 1e-4 = 0.1 mm steps, up to
// 6.5 m). InvalidArgument when a depth does not fit 16 bits at that scale.
absl::StatusOr<std::string> EncodeDepthPng16(const cv::Mat& depth_m, double metres_per_unit);

// The intrinsics sidecar as JSON: {"width_px","height_px","fx_px","fy_px","cx_px","cy_px","depth_scale_m"}
// (depth_scale_m = metres per PNG unit) plus "X_WS": {"position_m":[x,y,z],"quaternion_wxyz":[w,x,y,z]} (w >= 0),
// in that key order, indented by 2, ending in a newline.
std::string DepthIntrinsicsJson(const PinholeCamera& camera, double metres_per_unit, const Eigen::Isometry3d& X_WS);

// Writes `png_path` (16-bit depth) and, beside it, the sidecar `png_path` with its extension replaced by
// ".json" (appended when there is none). InvalidArgument for unencodable depth, Internal when a file cannot be
// written.
absl::Status WriteDepthPngWithIntrinsics(const SyntheticBinScene& scene, const std::string& png_path,
                                         double metres_per_unit = 1e-4);

}  // namespace binpick
