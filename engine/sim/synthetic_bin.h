#pragma once
// Synthetic bin-picking scenes with ground truth: N instances of one part mesh dropped into an open box (the bin),
// non-penetrating and piled, then a depth image rendered from a pinhole sensor above the bin by ray casting with
// Embree, with sensor-like noise (Gaussian depth noise, dropouts at grazing angles, random dropouts).
// Frames: W world; B bin (origin at the centre of the inner floor, +Z up, walls along +-X and +-Y), placed at X_WB;
// S sensor (PinholeCamera convention: +Z viewing); O part (the mesh's frame). Units SI (metres, radians).
// Free functions; thread-safe; deterministic for a given seed (bit-identical output).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/cloud/point_cloud.h"
#include "engine/mesh/bin_mesh.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

struct SyntheticBinParams {
  uint32_t seed = 1;
  int num_instances = 10;
  // Bin: inner size (x, y, wall height) in metres, wall and floor thickness, pose of B in W.
  Eigen::Vector3d bin_inner_size_m{0.40, 0.30, 0.20};
  double bin_wall_thickness_m = 0.01;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  // Drop: random orientation (uniform on SO(3)), random x/y keeping the rotated part's bounding box inside the
  // walls, then lowered until the first contact with the floor or a placed instance (found by ray casts from dense
  // surface samples both ways, then checked by point-in-mesh tests of the samples). Parts that do not fit (would
  // stick out above the walls) are retried up to max_attempts_per_instance, then skipped. Of the first
  // candidates_per_instance valid drops the one resting lowest is kept (denser, more bin-like piles).
  // Orientation of a dropped part: uniform on SO(3) (settle_tilt_max_rad < 0, the default: the hardest case for
  // recognition, but many parts then rest in poses no real part keeps), or "settled": resting on one face of its
  // bounding box, chosen with probability proportional to the face's area (a flat part mostly lies flat), turned
  // about the vertical at random and tilted by up to settle_tilt_max_rad about a random horizontal axis.
  double settle_tilt_max_rad = -1.0;
  int max_attempts_per_instance = 12;
  int candidates_per_instance = 3;
  double contact_gap_m = 0.0005;  // clearance kept at contact (> 0 so surfaces do not coincide)
  // Sensor; X_WS unset = 1 m above the inner floor centre, looking straight down (S +X = B +X, S +Y = B -Y).
  PinholeCamera camera;  // 640 x 480 by default
  std::optional<Eigen::Isometry3d> X_WS;
  // Noise: depth sigma = depth_sigma_m + depth_sigma_per_m2 * z^2 (metres); returns at incidence angles above
  // grazing_dropout_start_rad drop out with a probability rising linearly to 1 at grazing_dropout_full_rad;
  // random_dropout_fraction of the remaining returns drop out at random. All zero = a noise-free render.
  double depth_sigma_m = 0.0005;
  double depth_sigma_per_m2 = 0.0;
  double grazing_dropout_start_rad = 1.22;  // 70 deg
  double grazing_dropout_full_rad = 1.48;   // 85 deg
  double random_dropout_fraction = 0.002;
};

// One dropped part.
struct SyntheticInstance {
  Eigen::Isometry3d X_WO;
  Eigen::Isometry3d X_SO;
  int visible_pixels = 0;     // pixels where this instance is the first hit (before noise and dropouts)
  int silhouette_pixels = 0;  // pixels it would cover alone in the image (no bin, no other parts)
  double visible_fraction = 0.0;  // visible_pixels / silhouette_pixels (0 when it is outside the image)
};

struct SyntheticBinScene {
  cv::Mat depth_m;                   // CV_32FC1, camera.height_px x camera.width_px, Z in S (metres), 0 = no return
  cv::Mat instance_id;               // CV_32SC1, same size: index into instances of the first hit (before noise),
                                     // kBinLabel for the bin, kNoHitLabel for nothing
  PinholeCamera camera;
  Eigen::Isometry3d X_WS;
  Eigen::Isometry3d X_WB;
  std::vector<SyntheticInstance> instances;  // in drop order (later ones tend to lie on top)
  int requested_instances = 0;       // params.num_instances; instances.size() may be smaller if the bin is full
  TriangleMesh bin_mesh_W;           // walls + floor, closed boxes, in W
  double drop_s = 0.0, render_s = 0.0;  // wall-clock seconds

  static constexpr int32_t kBinLabel = -1;
  static constexpr int32_t kNoHitLabel = -2;
};

// Default sensor pose: `height_m` above the inner floor centre of the bin at X_WB, looking down along -Z_B.
Eigen::Isometry3d DefaultBinSensorPose(const Eigen::Isometry3d& X_WB, double height_m = 1.0);

// Drops the part (mesh_O in metres, closed mesh) and renders the scene. InvalidArgument for an empty or non-finite
// mesh, a part whose bounding sphere does not fit the bin, bad sizes, counts, noise or camera parameters, or a
// sensor that is not above the bin floor.
absl::StatusOr<SyntheticBinScene> MakeSyntheticBinScene(const TriangleMesh& part_mesh_O,
                                                        const SyntheticBinParams& params);

// The drop of MakeSyntheticBinScene alone (no render): the poses X_WO (W) of the parts it placed, in drop order
// (fewer than params.num_instances when the bin is full). Same validation and errors as MakeSyntheticBinScene;
// MakeSyntheticBinScene(mesh, params) places its instances exactly here.
absl::StatusOr<std::vector<Eigen::Isometry3d>> DropInstances(const TriangleMesh& part_mesh_O,
                                                             const SyntheticBinParams& params);

// Settling after parts were taken out: gravity, as far as a pick disturbs a pile.
struct SettleParams {
  double min_drop_m = 2e-4;  // a part that can fall at most this far (beyond the contact gap) stays where it is
  int max_passes = 8;        // bottom-up passes over all parts; stops early after a pass in which nothing moved
  // Tipping: a part whose centre of mass (uniform density), seen from above, lies more than stability_margin_m
  // outside its support polygon (the convex hull of where it touches what is under it, within contact_reach_m of
  // the contact gap) turns about the nearest edge of that polygon by tip_step_rad at a time (smaller when a full
  // step would enter something or a wall) and is lowered again, until it is stable, wedged, or max_tip_steps.
  // Nothing slides. false = lowered only, orientation kept.
  bool tip = true;
  double stability_margin_m = 0.0005;
  double contact_reach_m = 0.001;
  double tip_step_rad = 0.1745;  // 10 deg
  int max_tip_steps = 40;
};
struct SettleResult {
  int moved = 0;             // parts that were lowered or turned
  int tip_steps = 0;         // turns made
  int passes = 0;            // passes made (the last one moved nothing unless max_passes was reached)
  double max_drop_m = 0.0;   // the largest single lowering
  double settle_s = 0.0;     // wall-clock seconds
};

// Gravity for the parts in a bin (instances of part_mesh_O at X_WO_instances, W; modified in place), e.g. after
// some were taken out: every part that lost its support is lowered straight down until it touches the bin floor or
// another part (with bin.contact_gap_m kept), using the drop's contact search (ray casts both ways from dense
// surface samples, then point-in-mesh checks of the samples; an edge-edge contact the rays missed makes it stop
// higher); with settle.tip a part that then rests unstably (centre of mass beside its support) tips over its
// support's edge onto a stable pose (see SettleParams). Parts are processed bottom-up (lowest point first) in
// passes until a pass moves nothing. A part that rests stably does not move; nothing slides. Resolution: surfaces
// may come closer than the gap where the samples (diagonal / 50 apart) miss the closest point, rarely by up to
// ~0.1 mm into each other. The bin is bin.bin_inner_size_m / bin.bin_wall_thickness_m at bin.X_WB, the gap
// bin.contact_gap_m (the other fields of `bin` are ignored but must be valid). Deterministic. InvalidArgument as
// MakeSyntheticBinScene, or for a non-finite pose.
absl::StatusOr<SettleResult> SettleInstances(const TriangleMesh& part_mesh_O, const SyntheticBinParams& bin,
                                             std::vector<Eigen::Isometry3d>* X_WO_instances,
                                             const SettleParams& settle = {});

// Renders the bin (W) and instances of one part at X_WO_instances (W) as seen by `camera` at X_WS, with the noise
// model of `noise` (Gaussian depth, grazing and random dropouts; the drop fields are ignored), drawing the noise
// from `noise_seed`. depth_m CV_32FC1 (Z in S, 0 = no return); labels CV_32SC1 (index into X_WO_instances,
// kBinLabel, kNoHitLabel). MakeSyntheticBinScene renders with this; a simulated cell re-renders after a pick.
absl::Status RenderBinDepth(const TriangleMesh& part_mesh_O, const TriangleMesh& bin_mesh_W,
                            const std::vector<Eigen::Isometry3d>& X_WO_instances, const PinholeCamera& camera,
                            const Eigen::Isometry3d& X_WS, const SyntheticBinParams& noise, uint32_t noise_seed,
                            cv::Mat* depth_m, cv::Mat* labels);

// The rendered depth as an organized cloud in S (NaN where there is no return).
absl::StatusOr<PointCloud> SyntheticSceneCloud_S(const SyntheticBinScene& scene);

// Encodes depth_m as a 16-bit PNG (value = round(z / metres_per_unit), 0 = no return; 1e-4 = 0.1 mm steps, up to
// 6.5 m). InvalidArgument when a depth does not fit 16 bits at that scale.
absl::StatusOr<std::string> EncodeDepthPng16(const cv::Mat& depth_m, double metres_per_unit);

// The intrinsics sidecar as JSON: {"width_px","height_px","fx_px","fy_px","cx_px","cy_px","depth_scale_m"}
// (depth_scale_m = metres per PNG unit) plus "X_WS": {"position_m":[x,y,z],"quaternion_wxyz":[w,x,y,z]}.
std::string DepthIntrinsicsJson(const PinholeCamera& camera, double metres_per_unit, const Eigen::Isometry3d& X_WS);

// Writes `png_path` (16-bit depth) and, beside it, the sidecar `png_path` with its extension replaced by
// ".json" (appended when there is none). InvalidArgument for unencodable depth, Internal when a file cannot be
// written.
absl::Status WriteDepthPngWithIntrinsics(const SyntheticBinScene& scene, const std::string& png_path,
                                         double metres_per_unit = 1e-4);

}  // namespace binpick
