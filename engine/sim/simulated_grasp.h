#pragma once
// A physical gripper close in the simulated bin: whether a suction cup or a parallel gripper at TCP pose X_WT
// holds the part the grasp was meant for, among the true parts, and if not, why. The gripper approaches along
// +Z_T (T the TCP frame, as the grasp planner's X_WT); the rules:
//   - suction: every sampled point of the lip (a circle of cup_diameter_m in the plane z_T = lip_z_T_m) and the
//     cup's centre must meet the intended part's surface, seen along +Z_T, within seal_tolerance_m of the lip
//     plane and from its outside; a lip point over another part, over air or over the part's edge breaks the seal;
//   - parallel: the finger inner faces (x_T = +-half_opening_m, y_T within +-finger_half_width_m, z_T from
//     finger_z_min_m to finger_z_max_m) close along X_T; each must reach the intended part, and nothing else may
//     lie between them; a finger whose own volume (finger_thickness_m behind its inner face) holds part of any
//     part cannot get there.
// The intended part is the one whose solid holds the TCP, else the nearest within intended_tolerance_m of it (the
// planner puts the TCP inside the picked part: 2 mm into the face for the demo cup, between the fingers for the
// parallel gripper); none = an off-part grasp. Frames: W world, T TCP, O part; metres. Free function; thread-safe.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

struct SimulatedGripper {
  enum class Kind { kVacuum, kParallel };
  Kind kind = Kind::kParallel;
  // Suction cup (defaults: the demo cup, data/demo/vacuum_gripper.spec.json: 16 mm, TCP 2 mm into the face).
  double cup_diameter_m = 0.016;
  double lip_z_T_m = -0.002;
  double seal_tolerance_m = 0.0025;
  int lip_samples = 16;
  // Parallel fingers (defaults: data/demo/parallel_gripper.obj, 40 mm open, 20 x 50 mm finger faces, 10 mm thick).
  double half_opening_m = 0.020;
  double finger_half_width_m = 0.010;
  double finger_z_min_m = -0.050;
  double finger_z_max_m = 0.0;
  double finger_thickness_m = 0.010;
  double intended_tolerance_m = 0.005;
};

// Why a close held nothing (kHeld: it held the intended part).
enum class GraspOutcome { kHeld, kOffPart, kWrongPart, kNoSeal, kFingerInPart, kNothingBetweenFingers, kOtherPartBetween };
// "held", "off_part", "wrong_part", "no_seal", "finger_in_part", "nothing_between_fingers", "other_part_between".
const char* GraspOutcomeName(GraspOutcome outcome);

struct SimulatedGraspResult {
  GraspOutcome outcome = GraspOutcome::kOffPart;
  int intended = -1;   // index into the instances of the part the grasp was for (-1: off-part)
  int held = -1;       // the instance held (= intended when kHeld), else -1
  int other = -1;      // kWrongPart / kOtherPartBetween / kFingerInPart: the instance in the way (-1: none known)
  std::string detail;  // what was measured, for the run's report
};

// The close of `gripper` at X_WT among the instances of part_mesh_O (metres, closed) at X_WO_instances (W; an
// entry with present[i] false has been taken out). InvalidArgument for bad gripper dimensions or sizes that do not
// match; errors of the ray scene.
absl::StatusOr<SimulatedGraspResult> SimulateGrasp(const TriangleMesh& part_mesh_O,
                                                   const std::vector<Eigen::Isometry3d>& X_WO_instances,
                                                   const std::vector<bool>& present, const Eigen::Isometry3d& X_WT,
                                                   const SimulatedGripper& gripper);

}  // namespace binpick
