// binpick-cell: the robot-side pick loop, configured by one JSON file (see cell_loop.h and --help).
// Exit code 0 when the loop ended normally (belt empty, replay finished, max cycles), 1 when it stopped on an
// error (robot, vision, sensor, too many failed grasps), 2 for a bad configuration.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "clients/cell/cell_loop.h"

int main(int argc, char** argv) {
  CLI::App app{"binpick-cell: acquire -> PlanPicks -> move, until the belt/bin is empty or something goes wrong"};
  std::string config_path;
  app.add_option("--config", config_path, "JSON configuration file")->required();
  app.footer(
      "Config keys: server, token | token_file, cell, part, gripper, gripper_kind (parallel|vacuum;\n"
      "  default: the kind of the gripper on the server),\n"
      "  place_X_WT {position_m, quaternion_wxyz}, pre_grasp_offset_m, retreat_height_m, max_cycles (scans),\n"
      "  picks_per_scan (default 1: grasps taken from one reply, each independent of the earlier ones),\n"
      "  report_outcomes (default true: ReportPickOutcome per executed grasp),\n"
      "  max_empty_scans, max_shakes (default 0: when max_empty_scans scans in a row show parts but no grasp,\n"
      "  shake the bin and scan again up to this many times in a row), max_failed_grasps_in_a_row,\n"
      "  rpc_timeout_s, approach_speed / contact_speed\n"
      "  {linear_m_per_s, linear_m_per_s2, joint_rad_per_s, joint_rad_per_s2},\n"
      "  sensor {kind: folder, path | files} | {kind: depth_folder, path | files, intrinsics (default: the\n"
      "  .json beside each PNG)} | {kind: synthetic_belt, shape, parts, max_on_belt, lamps, time, seed} |\n"
      "  {kind: synthetic_bin, mesh, units (mm|m), parts, seed, settle_tilt_deg (default 20; < 0 random),\n"
      "  grasp_tolerance_m, bin_inner_size_m, record_dir (each scan + ground truth written there),\n"
      "  resettle (default true: the pile settles under gravity after the drop, each pick and a shake),\n"
      "  bin_wall_thickness_m, X_WB},\n"
      "  robot {kind: simulated, fail_grasps, fault_at_command} | {kind: ur, host, port, completion\n"
      "  (callback|timed), callback_host, callback_port, command_timeout_s, gripper_output, ...} |\n"
      "  {kind: tcp_line, host, port, convention, move_l_frame, move_j_frame, gripper_frame, ack_timeout_s, ...}");
  CLI11_PARSE(app, argc, argv);
  std::ifstream in(config_path);
  if (!in) {
    std::cerr << "binpick-cell: cannot read " << config_path << "\n";
    return 2;
  }
  nlohmann::json json;
  try {
    in >> json;
  } catch (const nlohmann::json::exception& e) {
    std::cerr << "binpick-cell: " << config_path << " is not valid JSON: " << e.what() << "\n";
    return 2;
  }
  const std::string base_dir = std::filesystem::absolute(config_path).parent_path().string();
  absl::StatusOr<binpick::cell::CellConfig> config = binpick::cell::ParseCellConfig(json, base_dir);
  if (!config.ok()) {
    std::cerr << "binpick-cell: " << config.status().message() << "\n";
    return 2;
  }
  absl::StatusOr<binpick::cell::CellRig> rig = binpick::cell::BuildCellRig(*config);
  if (!rig.ok()) {
    std::cerr << "binpick-cell: " << rig.status().message() << "\n";
    return 2;
  }
  binpick::client::Client client(config->server);
  const binpick::cell::CellRunSummary summary =
      binpick::cell::RunCellLoop(config->loop, client, *rig->sensor, *rig->robot, std::cout);
  if (rig->belt != nullptr) {
    std::cout << "synthetic belt: " << rig->belt->fed() << " fed, " << rig->belt->delivered() << " delivered, "
              << rig->belt->on_belt() << " left on the belt, " << rig->belt->waiting() << " not fed\n";
  }
  if (rig->bin != nullptr) {
    const binpick::cell::SyntheticBinSource& bin = *rig->bin;
    int misses = 0;
    for (const binpick::cell::BinGraspEvent& e : bin.grasps()) {
      if (e.taken) continue;
      ++misses;
      const Eigen::Vector3d p = 1e3 * e.p_WT;
      if (e.nearest_instance < 0) {
        std::printf("synthetic bin: grasp at [%.1f, %.1f, %.1f] mm held nothing: the bin is empty\n", p.x(), p.y(),
                    p.z());
      } else {
        std::printf("synthetic bin: grasp at [%.1f, %.1f, %.1f] mm held nothing: nearest part (instance %d) %.1f mm "
                    "from the TCP\n", p.x(), p.y(), p.z(), e.nearest_instance, 1e3 * e.distance_m);
      }
    }
    std::printf("synthetic bin: %d dropped, %d delivered, %d left in the bin (%d visible in the last scan); %d "
                "gripper closes, %d held nothing; %d shakes, %d settling moves\n", bin.dropped(), bin.delivered(),
                bin.in_bin(), bin.visible_in_last_frame(), static_cast<int>(bin.grasps().size()), misses,
                bin.shakes(), bin.settled_moves());
  }
  if (binpick::cell::IsErrorStop(summary.stop)) {
    std::cerr << "binpick-cell: stopped: " << summary.message << "\n";
    return 1;
  }
  return 0;
}
