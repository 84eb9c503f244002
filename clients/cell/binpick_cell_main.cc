// binpick-cell: the robot-side pick loop, configured by one JSON file (see cell_loop.h, cell_config.h and --help).
// Exit code 0 when the loop ended normally (belt empty, replay finished, max cycles), 1 when it stopped on an
// error (robot, vision, sensor, too many failed grasps), 2 for a bad configuration.

#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "clients/cell/cell_config.h"
#include "clients/cell/cell_loop.h"
#include "clients/cell/cell_rig.h"
#include "clients/cell/simulated_world_report.h"

int main(int argc, char** argv) {
  CLI::App app{"binpick-cell: acquire -> PlanPicks -> move, until the belt/bin is empty or something goes wrong"};
  std::string config_path;
  app.add_option("--config", config_path, "JSON configuration file")->required();
  app.footer(
      "Config keys: server (host:port, dns:///name:port or a list ip:port,ip:port: round robin over the healthy\n"
      "  replicas, PlanPicks retried on another when one fails), token | token_file, tls (default false), ca_cert,\n"
      "  client_cert + client_key (PEM files;\n"
      "  mTLS), cell, part, gripper, gripper_kind (parallel|vacuum;\n"
      "  default: the kind of the gripper on the server),\n"
      "  place_X_WT {position_m, quaternion_wxyz}, pre_grasp_offset_m, retreat_height_m, max_cycles (scans),\n"
      "  picks_per_scan (default 1: grasps taken from one reply, each independent of the earlier ones),\n"
      "  report_outcomes (default true: ReportPickOutcome per executed grasp and per refused one, NOT_ATTEMPTED),\n"
      "  max_empty_scans, max_shakes (default 0: when max_empty_scans scans in a row show parts but no grasp,\n"
      "  shake the bin and scan again up to this many times in a row), max_failed_grasps_in_a_row,\n"
      "  rpc_timeout_s, max_reconnects (default 0: stop when the robot link drops; else re-open it and resend the\n"
      "  failed command, at most this many attempts per run), reconnect_backoff_s (default 0.5, doubling),\n"
      "  approach_speed / contact_speed\n"
      "  workspace {min_m [x,y,z], max_m [x,y,z], max_tilt_deg} (world box every TCP target must be in; required\n"
      "  for ur and tcp_line robots; simulated default -1.5..1.5, -1.5..1.5, -0.5..1.5 m, any tilt),\n"
      "  {linear_m_per_s, linear_m_per_s2, joint_rad_per_s, joint_rad_per_s2},\n"
      "  sensor {kind: folder, path | files} | {kind: depth_folder, path | files, intrinsics (default: the\n"
      "  .json beside each PNG)} | {kind: cloud_folder, path | files, units (mm|m, required; optional sensor pose\n"
      "  X_WS in a .json beside each .ply/.pcd)} | {kind: synthetic_belt, shape, parts, max_on_belt, lamps, time, "
      "seed} |\n"
      "  {kind: synthetic_bin, mesh, units (mm|m), parts, seed, settle_tilt_deg (default 20; < 0 random),\n"
      "  grasp_tolerance_m, bin_inner_size_m, record_dir (each scan + ground truth written there),\n"
      "  resettle (default true: the pile settles under gravity after the drop, each pick and a shake),\n"
      "  bin_wall_thickness_m, X_WB},\n"
      "  robot {kind: simulated, fail_grasps, fault_at_command} | {kind: ur, host, port, completion\n"
      "  (callback|timed), callback_host, callback_port, command_timeout_s, gripper_output, ...} |\n"
      "  {kind: tcp_line, host, port, convention, move_l_frame, move_j_frame, gripper_frame, ack_timeout_s, ...}");
  CLI11_PARSE(app, argc, argv);
  absl::StatusOr<binpick::cell::CellConfig> config = binpick::cell::LoadCellConfig(config_path);
  if (!config.ok()) {
    std::cerr << "binpick-cell: " << config.status().message() << "\n";
    return 2;
  }
  absl::StatusOr<binpick::cell::CellRig> rig = binpick::cell::BuildCellRig(*config);
  if (!rig.ok()) {
    std::cerr << "binpick-cell: " << rig.status().message() << "\n";
    return 2;
  }
  if (const std::string warning = binpick::client::PlaintextWarning(config->server); !warning.empty()) {
    std::cerr << "binpick-cell: " << warning << "\n";
  }
  binpick::client::Client client(config->server);
  const binpick::cell::CellRunSummary summary =
      binpick::cell::RunCellLoop(config->loop, client, *rig->sensor, *rig->robot, std::cout);
  if (rig->belt != nullptr) std::cout << binpick::cell::SimulatedBeltReport(*rig->belt);
  if (rig->bin != nullptr) std::cout << binpick::cell::SimulatedBinReport(*rig->bin);
  if (binpick::cell::IsErrorStop(summary.stop)) {
    std::cerr << "binpick-cell: stopped: " << summary.message << "\n";
    return 1;
  }
  return 0;
}
