#pragma once
// Where the cell loop gets its images: a folder (or a list) of recorded 2D images or 16-bit depth PNGs replayed in
// order, the synthetic conveyor (a simulated cell whose parts are removed when the simulated robot picks them, so
// the belt empties), or the synthetic bin (synthetic_bin_source.h, the 3D counterpart). Not thread-safe; one loop
// owns a source.

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "engine/calibration/homography.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_conveyor_image.h"

namespace binpick::cell {

// One acquired image, ready for PlanPicksRequest.image, or a depth image for PlanPicksRequest.depth_image.
struct SensorFrame {
  std::string data;           // encoded (PNG/JPEG) or raw GRAY8 bytes; depth: a 16-bit gray PNG
  bool raw_gray8 = false;     // data is width_px * height_px gray bytes
  int width_px = 0, height_px = 0;
  bool depth = false;         // a depth image with the pinhole intrinsics below (the 3D path)
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  double depth_scale_m = 0;   // metres per PNG unit
  std::string label;          // file name or "synthetic #n"
  // A point cloud (cloud_folder_source.h) for PlanPicksRequest.cloud: data holds packed little-endian float32 xyz
  // in metres, normals_xyz_f32 the same for normals (empty: none); in the sensor frame S, or in world W when
  // in_world (then p_WS_m is where the sensor was).
  bool cloud = false;
  std::string normals_xyz_f32;
  bool in_world = false;
  Eigen::Vector3d p_WS_m = Eigen::Vector3d::Zero();
};

// Depth intrinsics as `binpick-synth bin` writes them beside its PNG (and `binpick pick --intrinsics` reads):
// {"fx_px","fy_px","cx_px","cy_px","depth_scale_m"}; other keys are ignored.
struct DepthIntrinsics {
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0, depth_scale_m = 0;
};
// NotFound for a missing file, InvalidArgument for a file without those five positive numbers.
absl::StatusOr<DepthIntrinsics> ReadDepthIntrinsicsFile(const std::string& path);

class SensorSource {
 public:
  virtual ~SensorSource() = default;
  // The next image; nullopt when the source has no more (replay finished). Errors: unreadable file etc.
  virtual absl::StatusOr<std::optional<SensorFrame>> Next() = 0;
  virtual std::string Describe() const = 0;
  // Shakes (stirs, vibrates) what the sensor looks at so the parts come to lie differently, as a cell does when
  // its vision finds nothing pickable although parts remain (CellLoopOptions::max_shakes). The next Next() shows
  // the result. Unimplemented (the default) when this source cannot be shaken (a replay, a real sensor without a
  // shaker); another error when the shake failed.
  virtual absl::Status Shake();
  // What the last Shake() did, in words ("re-dropped 9 parts, seed ..."); empty before the first.
  virtual std::string LastShake() const { return ""; }
};

// Replays *.png / *.jpg / *.jpeg files of a folder in name order (bytes sent as they are), or a given list of
// files in the given order. Depth mode (depth = true): only *.png, each a 16-bit gray PNG sent as a depth image;
// its intrinsics come from the JSON beside it (same name, extension .json, as `binpick-synth bin` writes it) or,
// when there is none, from `intrinsics_path`; a PNG that is not 16-bit gray or has no intrinsics is a sensor error
// when it comes up.
class FolderReplaySource : public SensorSource {
 public:
  // NotFound when the folder does not exist, InvalidArgument when it holds no image.
  static absl::StatusOr<std::unique_ptr<FolderReplaySource>> Open(const std::string& folder, bool depth = false,
                                                                  const std::string& intrinsics_path = "");
  // NotFound for a listed file that does not exist, InvalidArgument for an empty list.
  static absl::StatusOr<std::unique_ptr<FolderReplaySource>> OpenFiles(const std::vector<std::string>& files,
                                                                       bool depth = false,
                                                                       const std::string& intrinsics_path = "");
  absl::StatusOr<std::optional<SensorFrame>> Next() override;
  std::string Describe() const override;
  const std::vector<std::string>& files() const { return files_; }

 private:
  std::string folder_;
  std::vector<std::string> files_;
  bool depth_ = false;
  std::string intrinsics_path_;
  size_t next_ = 0;
};

// Renders a 640 x 480 gray conveyor image of flat parts at given poses in the robot plane (z = 0), with the lamp /
// time-of-day lighting and camera noise of engine/sim/synthetic_conveyor_image (a simplified copy: that
// renderer places parts at random and cannot take poses). Deterministic for a given noise seed.
absl::StatusOr<cv::Mat> RenderConveyorAtPoses(const PlanarShape& shape, const SyntheticConveyorParams& params,
                                              const std::vector<PlanePose2d>& poses_W, uint32_t noise_seed);

struct SyntheticBeltOptions {
  std::string shape = "l_pipe_joint";   // l_pipe_joint, t_bracket, notched_washer
  int total_parts = 20;                 // parts fed onto the belt over the run
  int max_on_belt = 4;                  // the camera sees at most this many at once; more are fed as room frees up
  int lamps = 4;
  TimeOfDay time_of_day = TimeOfDay::kDay;
  uint32_t seed = 1;
  double grasp_tolerance_m = 0.002;     // TCP may lie this far outside the outline and still take the part
  double max_tilt_deg = 20.0;           // a grasp whose approach tilts more from straight down takes nothing
};

// The simulated conveyor cell. Poses are X_WO on the plane z = 0 of the seed's homography (SeedConveyorHomography).
class SyntheticBeltSource : public SensorSource {
 public:
  static absl::StatusOr<std::unique_ptr<SyntheticBeltSource>> Create(const SyntheticBeltOptions& options);
  absl::StatusOr<std::optional<SensorFrame>> Next() override;  // never nullopt: an empty belt is an image too
  std::string Describe() const override;

  // The world side of the simulated robot: closing the gripper with the TCP at X_WT takes the part whose outline
  // holds the TCP (within grasp_tolerance_m, at the part's height, approach near vertical). True if one was taken.
  bool TryGrasp(const Eigen::Isometry3d& X_WT);
  // The held part is released (counted as delivered).
  void Release(const Eigen::Isometry3d& X_WT);
  // A vibrating belt (a flexible feeder): the parts in view are scattered to fresh random places (seeded, no
  // overlaps, as they are fed); none is lost.
  absl::Status Shake() override;
  std::string LastShake() const override { return last_shake_; }
  int shakes() const { return shakes_; }

  int fed() const { return fed_; }
  int on_belt() const { return static_cast<int>(on_belt_.size()); }
  int waiting() const { return options_.total_parts - fed_; }
  int delivered() const { return delivered_; }
  int held() const { return held_; }
  const std::vector<PlanePose2d>& poses_on_belt() const { return on_belt_; }

 private:
  explicit SyntheticBeltSource(SyntheticBeltOptions options, PlanarShape shape);
  absl::Status TopUp();

  SyntheticBeltOptions options_;
  PlanarShape shape_;
  SyntheticConveyorParams params_;
  std::mt19937 rng_;
  std::vector<PlanePose2d> on_belt_;
  double top_z_m_ = 0;
  int fed_ = 0, delivered_ = 0, held_ = 0, frames_ = 0, shakes_ = 0;
  std::string last_shake_;
};

}  // namespace binpick::cell
