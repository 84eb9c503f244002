#pragma once
// What one cell loop does (cell_loop.h): which part to pick with which gripper, where to put it, how the robot
// moves, and when the loop stops. Filled by ParseCellConfig (cell_config.h) or by hand; a plain value.

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/v1/picks.pb.h"
#include "clients/cell/move_check.h"
#include "clients/cell/robot_driver.h"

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
  // Every pose of a pick motion (pre-grasp, grasp, retreat, above place, place) must pass CheckMove with these
  // limits before the motion's first command is sent; a grasp that does not is not attempted (move_check.h).
  MoveLimits workspace;
  MotionSpeed approach_speed;              // MoveJ to pre-grasp / above place, and retreats
  MotionSpeed contact_speed{0.05, 0.5, 0.5, 1.0};  // the last MoveL into the grasp and onto the place pose
  int max_cycles = 1000;                   // scans (0 = no limit)
  int picks_per_scan = 1;                  // grasps executed from one PlanPicks reply at most (see cell_loop.h)
  bool report_outcomes = true;             // ReportPickOutcome after every executed or refused grasp
  int max_empty_scans = 2;                 // scans in a row without a grasp before stopping (or shaking)
  // When max_empty_scans scans in a row give no grasp although they show parts (not all NO_PARTS), the loop asks
  // the sensor source to shake the bin and scans again, at most max_shakes times in a row (a successful pick resets
  // the count); then it stops with nothing_pickable. 0 = never shake (stop at once). A source that cannot be shaken
  // stops the loop (nothing_pickable) with a message that says so.
  int max_shakes = 0;
  int max_failed_grasps_in_a_row = 3;      // grasps in a row that held nothing before stopping
  std::chrono::milliseconds rpc_timeout{10000};
  // A robot command that fails because the link dropped (Unavailable) is sent again after RobotDriver::Reconnect,
  // waiting reconnect_backoff before the first attempt and twice as long before each next one (at most 16x); at
  // most max_reconnects attempts over the whole run (0 = stop at the first drop). The pick in flight goes on from the
  // failed command (absolute targets and gripper outputs: resending is safe), so no pick is repeated or lost.
  int max_reconnects = 0;
  std::chrono::milliseconds reconnect_backoff{500};
  // Eye-in-hand (the sensor rides on the robot flange; config "scan_stations"): before each scan the robot moves
  // (MoveJ, checked like every move) to the next of these flange poses X_WE in turn, the driver reports the flange
  // pose it measures there, standing still (RobotDriver::FlangePoseAtCapture), the sensor captures, and the scan
  // goes to PlanPicks with that pose (PlanPicksRequest.x_we). Empty = a fixed sensor (no x_we sent).
  std::vector<Eigen::Isometry3d> scan_stations;
  // The TCP T in the flange E (the tool offset set on the robot; config "X_ET"): the TCP target of a station is
  // X_WE * X_ET.
  Eigen::Isometry3d X_ET = Eigen::Isometry3d::Identity();
  // Optional observer: called with every PlanPicks reply (scan number from 1) before any grasp of it is executed.
  std::function<void(int scan, const binpick::v1::PlanPicksResponse& reply)> on_reply;
};

}  // namespace binpick::cell
