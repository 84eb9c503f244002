#pragma once
// The robot-side pick loop (seed 000's control module, seed 001's arm side): acquire an image -> PlanPicks ->
// best grasp -> pre-grasp (backed off along the TCP's approach axis +Z_T), grasp, close / suction on, retreat
// (straight up in W), place (above, down, open, up) -> next. Stops safely: after a robot error, a vision call that
// fails (timeout, dropped connection, refused) or a sensor error no further command is sent; after
// max_empty_scans scans in a row without a grasp (belt/bin empty or nothing pickable), at the end of a replay, or
// after max_cycles. With max_shakes > 0, nothing pickable although parts are seen makes the loop shake the bin
// (SensorSource::Shake) and scan again instead, up to max_shakes times in a row. One line per cycle and a summary go to the given stream. Not thread-safe; one loop per cell.
//
// Several picks per scan (picks_per_scan > 1): after the grasp on detection d the loop may take another grasp of
// the same reply without scanning again, but only one on a detection not yet picked in this scan whose
// independent_of_detections lists every detection already picked in this scan (the server's word that removing
// those parts leaves it valid). The first such grasp in rank order is taken; the loop scans again when none
// qualifies, when a grasp held nothing, or after picks_per_scan grasps. Every executed grasp is reported to the
// server (ReportPickOutcome) unless report_outcomes is off.

#include <chrono>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "clients/cell/robot_driver.h"
#include "clients/cell/sensor_source.h"
#include "clients/cell/simulated_robot.h"
#include "clients/cell/synthetic_bin_source.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cell/ur_script_driver.h"
#include "clients/cpp/binpick_client.h"

namespace binpick::cell {

struct CellLoopOptions {
  std::string cell;                        // "cells/{cell}"
  std::string part;                        // "parts/{part}"; empty = the cell's default
  std::string gripper;                     // "grippers/{gripper}"; empty = the cell's default
  bool suction = false;                    // vacuum gripper: suction on/off instead of close/open
  // Ask the server for the gripper's kind (the named gripper, else the cell's default) before the first move and
  // set `suction` from it (VACUUM: suction on/off); a failed lookup keeps `suction` as given. The config sets
  // this when it has no "gripper_kind".
  bool gripper_kind_from_server = false;
  Eigen::Isometry3d X_W_place = Eigen::Isometry3d::Identity();  // TCP pose where the part is released
  double pre_grasp_offset_m = 0.08;        // pre-grasp: this far back along -Z_T from the grasp
  double retreat_height_m = 0.10;          // after grasping and above the place pose: this far up along +Z_W
  MotionSpeed approach_speed;              // MoveJ to pre-grasp / above place, and retreats
  MotionSpeed contact_speed{0.05, 0.5, 0.5, 1.0};  // the last MoveL into the grasp and onto the place pose
  int max_cycles = 1000;                   // scans (0 = no limit)
  int picks_per_scan = 1;                  // grasps executed from one PlanPicks reply at most (see above)
  bool report_outcomes = true;             // ReportPickOutcome after every executed grasp
  int max_empty_scans = 2;                 // scans in a row without a grasp before stopping (or shaking)
  // When max_empty_scans scans in a row give no grasp although they show parts (not all NO_PARTS), the loop asks
  // the sensor source to shake the bin and scans again, at most max_shakes times in a row (a successful pick resets
  // the count); then it stops with nothing_pickable. 0 = never shake (stop at once). A source that cannot be shaken
  // stops the loop (nothing_pickable) with a message that says so.
  int max_shakes = 0;
  int max_failed_grasps_in_a_row = 3;      // grasps in a row that held nothing before stopping
  std::chrono::milliseconds rpc_timeout{10000};
  // Optional observer: called with every PlanPicks reply (scan number from 1) before any grasp of it is executed.
  std::function<void(int scan, const binpick::v1::PlanPicksResponse& reply)> on_reply;
};

// Why the loop ended.
enum class StopReason {
  kBeltEmpty,          // max_empty_scans scans in a row said NO_PARTS
  kNothingPickable,    // max_empty_scans scans in a row without a grasp, not all NO_PARTS (see the cycle lines)
  kReplayFinished,     // the sensor source has no more images
  kMaxCycles,
  kTooManyFailedGrasps,
  kRobotError,         // a robot command failed (timeout, dropped connection, robot error): no further moves
  kVisionError,        // PlanPicks failed (server unreachable, deadline, refused)
  kSensorError,
};
const char* StopReasonName(StopReason reason);
// Normal ends (belt empty, replay finished, max cycles) are not errors.
bool IsErrorStop(StopReason reason);

// One record per executed grasp, and one per scan that executed none.
struct CycleRecord {
  int cycle = 0;                 // the scan (1-based)
  int pick_in_scan = 0;          // 1 for the first grasp of a scan, 2.. for further ones; 0 when none was taken
  std::string outcome;           // picked, grasp_failed, no_parts, not_pickable, poor_image, robot_error, ...
  double vision_ms = 0;          // PlanPicks round trip seen by the cell (0 for the 2nd.. grasp of a scan)
  double total_ms = 0;           // acquire + vision + robot (robot only for the 2nd.. grasp of a scan)
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  // the grasp taken (when one was)
  int detection_id = -1;         // of the grasp taken
  std::string grasp_point;
  std::vector<int> independent_of_detections;  // as the reply gave it for the grasp taken
};

struct CellRunSummary {
  StopReason stop = StopReason::kMaxCycles;
  std::string message;           // why, in words (the error text for error stops)
  int cycles = 0, picks = 0, failed_grasps = 0, empty_scans = 0;  // cycles = scans (PlanPicks calls)
  int shakes = 0;                // bin shakes (SensorSource::Shake calls that succeeded)
  int report_errors = 0;         // ReportPickOutcome calls that failed (logged; the loop goes on)
  std::vector<CycleRecord> records;
  // Over records that executed a grasp (picked or grasp_failed).
  double vision_ms_median = 0, vision_ms_mean = 0, total_ms_median = 0, total_ms_mean = 0;
  // Cycle time per successful pick over the whole run: all PlanPicks time / picks, wall time of the run / picks.
  double run_ms = 0, vision_ms_per_pick = 0, total_ms_per_pick = 0;
};

// Runs the loop until it stops. `robot` must not be connected to anything else. `out` gets the cycle lines.
CellRunSummary RunCellLoop(const CellLoopOptions& options, client::Client& vision, SensorSource& sensor,
                           RobotDriver& robot, std::ostream& out);

// The whole binpick-cell configuration (JSON file; see clients/cell/README section in the report / main --help).
struct CellConfig {
  client::ClientOptions server;
  CellLoopOptions loop;
  nlohmann::json sensor;         // {"kind":"folder"|"depth_folder","path":..|"files":[..]} |
                                 // {"kind":"synthetic_belt",..} | {"kind":"synthetic_bin","mesh":..,..}
  nlohmann::json robot;          // {"kind":"simulated"|"ur"|"tcp_line", ..}
};

// Parses and checks the configuration. InvalidArgument naming the field on any error. `base_dir` resolves
// relative paths (token_file, sensor path / files / mesh / intrinsics).
absl::StatusOr<CellConfig> ParseCellConfig(const nlohmann::json& json, const std::string& base_dir);

// The parts built from a configuration. When the sensor is the synthetic belt or bin and the robot is simulated,
// the robot's gripper acts on the belt / bin (a simulated cell).
struct CellRig {
  std::unique_ptr<SensorSource> sensor;
  std::unique_ptr<RobotDriver> robot;
  SyntheticBeltSource* belt = nullptr;       // when the sensor is the synthetic belt
  SyntheticBinSource* bin = nullptr;         // when the sensor is the synthetic bin
  SimulatedRobot* simulated = nullptr;       // when the robot is simulated
};
absl::StatusOr<CellRig> BuildCellRig(const CellConfig& config);

}  // namespace binpick::cell
