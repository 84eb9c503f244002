#pragma once
// The robot-side pick loop (seed 000's control module, seed 001's arm side), one scan after the other as in seed
// 000's Figure 2: acquire an image (SensorSource) -> recognise (PlanPicks on binpickd) -> choose the grasp
// (grasp_choice.h) -> move: pre-grasp (backed off along the TCP's approach axis +Z_T), grasp, close / suction on,
// retreat (straight up in W), place (above, down, open, up) (pick_motion.h) -> report (a log line, the outcome to
// the server) -> next. Stops safely: after a robot error, a vision call that fails (timeout, dropped connection,
// refused) or a sensor error no further command is sent; after max_empty_scans scans in a row without a grasp
// (belt/bin empty or nothing pickable), at the end of a replay, or after max_cycles. With max_shakes > 0, nothing
// pickable although parts are seen makes the loop shake the bin (SensorSource::Shake) and scan again instead, up to
// max_shakes times in a row. One line per cycle and a summary go to the given stream (cell_report.h). Not
// thread-safe; one loop per cell.
//
// Several picks per scan (picks_per_scan > 1): after the grasp on detection d the loop may take another grasp of
// the same reply without scanning again, but only one on a detection not yet picked in this scan whose
// independent_of_detections lists every detection already picked in this scan (the server's word that removing
// those parts leaves it valid). The first such grasp in rank order is taken; the loop scans again when none
// qualifies, when a grasp held nothing, or after picks_per_scan grasps. Every executed grasp is reported to the
// server (ReportPickOutcome) unless report_outcomes is off, and so is every grasp whose move the move check refused
// (outcome NOT_ATTEMPTED, with the check's reason).
//
// Eye-in-hand (scan_stations set: the sensor rides on the robot flange): each scan starts with a MoveJ of the
// flange to the next station in turn (checked like every move), then asks the driver for the flange pose it
// measures there (RobotDriver::FlangePoseAtCapture; the robot stands still once the move is confirmed), captures,
// and sends that pose as PlanPicksRequest.x_we. A refused or failed station move, or no flange pose, stops the loop
// as a robot error before anything is captured.

#include <ostream>

#include "clients/cell/cell_loop_options.h"
#include "clients/cell/cell_run_summary.h"
#include "clients/cell/robot_driver.h"
#include "clients/cell/sensor_source.h"
#include "clients/cpp/binpick_client.h"

namespace binpick::cell {

// Runs the loop until it stops. `robot` must not be connected to anything else. `out` gets the cycle lines.
CellRunSummary RunCellLoop(const CellLoopOptions& options, client::Client& vision, SensorSource& sensor,
                           RobotDriver& robot, std::ostream& out);

}  // namespace binpick::cell
