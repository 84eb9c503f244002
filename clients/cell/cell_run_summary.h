#pragma once
// What a cell loop run did (cell_loop.h): why it stopped, one record per executed grasp or empty scan, counts and
// timing figures. Plain values; filled by the loop and the report (cell_report.h).

#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace binpick::cell {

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
// The reason as the summary line prints it ("belt_empty", "robot_error", ...).
const char* StopReasonName(StopReason reason);
// Normal ends (belt empty, replay finished, max cycles) are not errors.
bool IsErrorStop(StopReason reason);

// One record per executed grasp, and one per scan that executed none.
struct CycleRecord {
  int cycle = 0;                 // the scan (1-based)
  int pick_in_scan = 0;          // 1 for the first grasp of a scan, 2.. for further ones; 0 when none was taken
  std::string outcome;           // picked, grasp_failed, no_parts, not_pickable, poor_image, robot_error,
                                 // not_attempted (the move check refused the grasp's motion), ...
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
  int reconnect_attempts = 0;    // RobotDriver::Reconnect calls after a dropped robot link (max_reconnects)
  int refused_grasps = 0;        // grasps not attempted: their motion failed the move check (move_check.h)
  std::vector<CycleRecord> records;
  // Over records that executed a grasp (picked or grasp_failed).
  double vision_ms_median = 0, vision_ms_mean = 0, total_ms_median = 0, total_ms_mean = 0;
  // Cycle time per successful pick over the whole run: all PlanPicks time / picks, wall time of the run / picks.
  double run_ms = 0, vision_ms_per_pick = 0, total_ms_per_pick = 0;
};

}  // namespace binpick::cell
