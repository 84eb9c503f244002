#pragma once
// The simulated 3D bin cell: a seeded synthetic bin of dropped parts (engine/sim/synthetic_bin.h, the same drop
// as `binpick-synth bin`) seen by a pinhole depth sensor above it, sent as 16-bit depth PNG + intrinsics. When the
// simulated robot closes its gripper: with `gripper` set (config "sensor.gripper"), the physical rule of
// engine/sim/simulated_grasp.h (the cup's lip seals on the intended part's face, or both fingers close on it with
// nothing else between them), a failed close reported with its cause; without it, the ground-truth instance
// nearest to the TCP is taken out of the scene if the TCP lies inside it or within grasp_tolerance_m of its
// surface; otherwise the grasp holds nothing (a real failure). The next scan is rendered without the removed parts. With `resettle` (the default) the pile settles
// under gravity (SettleInstances) right after the drop, after every part taken out and after a shake: a part that
// lost its support is lowered straight down until it touches the floor or another part, and a part resting with
// its centre of mass beside its support tips over onto a stable pose; without it, the first scan is the drop's own
// render (= `binpick-synth bin`) and what lay on a removed part stays where it was, floating. Shake() drops the
// parts left into the bin again (the same count, a fresh seed per shake), as a cell's bin shaker stirs the pile
// when nothing is pickable. Not thread-safe; one loop owns it.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "clients/cell/sensor_source.h"
#include "engine/mesh/embree_scene.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/simulated_grasp.h"
#include "engine/sim/synthetic_bin.h"

namespace binpick::cell {

struct SyntheticBinOptions {
  std::string mesh_path;                  // the part mesh (.obj .stl .ply .off); the part PlanPicks looks for
  double metres_per_unit = 1e-3;          // mesh units (mm by default, like the demo mesh)
  int parts = 20;                         // parts dropped into the bin
  uint32_t seed = 7;                      // drop and noise seed (frame 1 = `binpick-synth bin --seed` output)
  // The bin: inner size, wall thickness, pose in W. Defaults = data/demo/bin_cell.json (the demo-bin cell).
  Eigen::Vector3d bin_inner_size_m{0.40, 0.30, 0.20};
  double bin_wall_thickness_m = 0.01;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  double grasp_tolerance_m = 0.005;       // TCP this far outside the nearest part still takes it
  // Parts rest on a face with up to this tilt (SyntheticBinParams::settle_tilt_max_rad; config key
  // "settle_tilt_deg", default 20); negative = uniform random orientations, as `binpick-synth bin` drops them.
  double settle_tilt_max_rad = 20.0 * M_PI / 180.0;
  double depth_scale_m = 1e-4;            // metres per PNG unit
  // The pile settles under gravity after the drop, after each part taken out and after a shake (config key
  // "resettle", default true; see the file comment).
  bool resettle = true;
  // When set (config key "record_dir"): every scan is also written there as scan_NNN.png (16-bit depth),
  // scan_NNN.json (intrinsics + X_WS, what `binpick pick --intrinsics` reads) and scan_NNN.truth.json (the parts
  // still in the bin: scene index, X_WO, first-hit pixels in this scan), to replay and diagnose a scan.
  std::string record_dir;
  // The physical grasp rule's gripper (config key "gripper": {"kind": "parallel" | "vacuum", dimensions}); unset =
  // the TCP-distance rule above.
  std::optional<SimulatedGripper> gripper;
  // Eye-in-hand (config key "X_ES"): the sensor rides on the robot flange at X_ES, and every scan is rendered from
  // X_WS = X_WE * X_ES with X_WE the flange pose SetFlange gives at that moment (the simulated robot's); the first
  // scan is then rendered too, not the drop's own image. Unset = the fixed sensor above the bin.
  std::optional<Eigen::Isometry3d> X_ES;
};

// What happened at one gripper close.
struct BinGraspEvent {
  Eigen::Vector3d p_WT = Eigen::Vector3d::Zero();
  int nearest_instance = -1;      // index into the scene's instances (-1: bin empty)
  double distance_m = 0;          // TCP to that instance (0 = inside)
  bool taken = false;
  // With the physical rule: its outcome (kHeld when taken), the part the grasp was for and what was measured.
  std::optional<GraspOutcome> outcome;
  int intended_instance = -1;
  std::string detail;
};

class SyntheticBinSource : public SensorSource {
 public:
  // InvalidArgument for a bad mesh, counts or sizes; NotFound for a missing mesh file.
  static absl::StatusOr<std::unique_ptr<SyntheticBinSource>> Create(const SyntheticBinOptions& options);
  // Eye-in-hand: where the flange is when a scan is taken (the simulated robot's FlangePoseAtCapture).
  using FlangePose = std::function<absl::StatusOr<Eigen::Isometry3d>()>;
  void SetFlange(FlangePose flange) { flange_ = std::move(flange); }
  // Never nullopt: an empty bin is a depth image too. Eye-in-hand without SetFlange: FailedPrecondition.
  absl::StatusOr<std::optional<SensorFrame>> Next() override;
  std::string Describe() const override;

  // The world side of the simulated robot (see the file comment). True if a part was taken; with `resettle` the
  // parts left settle right after (a settling error comes back from the next Next()).
  bool TryGrasp(const Eigen::Isometry3d& X_WT);
  void Release(const Eigen::Isometry3d& X_WT);
  // The bin shaker: the parts still in the bin are dropped again into the empty bin (DropInstances, the same count,
  // seed derived from `seed` and the shake number, orientations settled as configured), replacing the scene's
  // instances (indices of earlier grasp events refer to the scene before). Internal error if the drop cannot place
  // them all.
  absl::Status Shake() override;
  std::string LastShake() const override { return last_shake_; }

  // The scene's instances: those of the last drop (the first one, or the last shake) as they lie now (settled),
  // removed() marks the taken. depth_m, instance_id and the instances' visible_* figures are those of the first
  // drop's own render (before any settling).
  const SyntheticBinScene& scene() const { return scene_; }
  const Eigen::Isometry3d& X_WS() const { return scene_.X_WS; }
  int dropped() const { return dropped_; }  // parts the first drop placed
  int in_bin() const;
  int shakes() const { return shakes_; }
  int settled_moves() const { return settled_moves_; }  // part movements by resettling over the run
  // Instances still in the bin with at least one first-hit pixel in the last rendered frame.
  int visible_in_last_frame() const { return visible_in_last_frame_; }
  int delivered() const { return delivered_; }
  const std::vector<BinGraspEvent>& grasps() const { return grasps_; }
  const std::vector<bool>& removed() const { return removed_; }

 private:
  SyntheticBinSource() = default;
  // SettleInstances on the parts still in the bin (scene_ updated, settled_moves_ counted).
  absl::Status SettleRemaining();
  // The physical rule (options_.gripper set): fills the event's outcome; true when the intended part is held.
  bool TryPhysicalGrasp(const Eigen::Isometry3d& X_WT, BinGraspEvent* event);
  absl::Status Record(int scan, const std::string& png, const std::vector<int>& index,
                      const std::vector<int>& seen_px) const;

  SyntheticBinOptions options_;
  SyntheticBinParams params_;
  TriangleMesh mesh_O_;
  std::unique_ptr<EmbreeScene> part_O_;   // the part alone in O, for inside tests
  SyntheticBinScene scene_;
  std::vector<bool> removed_;
  std::vector<BinGraspEvent> grasps_;
  int frames_ = 0, held_ = 0, delivered_ = 0, visible_in_last_frame_ = 0;
  int dropped_ = 0, shakes_ = 0, settled_moves_ = 0;
  absl::Status settle_error_;
  bool drop_render_is_current_ = true;  // scene_.depth_m shows the instances as they are (nothing settled since)
  std::string last_shake_;
  FlangePose flange_;
};

}  // namespace binpick::cell
