#pragma once
// The depth render of a synthetic bin: the bin and instances of one part as a pinhole sensor S sees them, by ray
// casting with Embree, with sensor-like noise (Gaussian depth noise, dropouts at grazing angles, random dropouts).
// Frames W world, S sensor (PinholeCamera convention: +Z viewing), O part. Free functions; thread-safe;
// deterministic for a given noise seed (bit-identical output).

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/synthetic_bin_params.h"

namespace binpick {

// Labels of the rendered label image besides the instance indices (>= 0): the bin, and no hit.
inline constexpr int32_t kRenderedBinLabel = -1;
inline constexpr int32_t kRenderedNoHitLabel = -2;

// Direction in S of the ray through the centre of pixel (u, v), scaled to (x/z, y/z, 1): a hit at distance t along
// it lies at Z_S = t.
inline Eigen::Vector3f PixelRayDirection_S(const PinholeCamera& camera, int u, int v) {
  return Eigen::Vector3f(static_cast<float>((u - camera.cx_px) / camera.fx_px),
                         static_cast<float>((v - camera.cy_px) / camera.fy_px), 1.0f);
}

// Renders the bin (W) and instances of one part at X_WO_instances (W) as seen by `camera` at X_WS, with the noise
// model of `noise` (Gaussian depth, grazing and random dropouts; the drop fields are ignored), drawing the noise
// from `noise_seed`. depth_m CV_32FC1 (Z in S, 0 = no return); labels CV_32SC1 (index into X_WO_instances of the
// first hit before noise, kRenderedBinLabel, kRenderedNoHitLabel). MakeSyntheticBinScene renders with this; a
// simulated cell re-renders after a pick.
absl::Status RenderBinDepth(const TriangleMesh& part_mesh_O, const TriangleMesh& bin_mesh_W,
                            const std::vector<Eigen::Isometry3d>& X_WO_instances, const PinholeCamera& camera,
                            const Eigen::Isometry3d& X_WS, const SyntheticBinParams& noise, uint32_t noise_seed,
                            cv::Mat* depth_m, cv::Mat* labels);

}  // namespace binpick
