#include "clients/cell/cell_loop.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Eigen::Isometry3d ToIsometry(const v1::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (pose.position_m_size() == 3) X.translation() = Eigen::Vector3d(pose.position_m(0), pose.position_m(1), pose.position_m(2));
  if (pose.quaternion_wxyz_size() == 4) {
    X.linear() = Eigen::Quaterniond(pose.quaternion_wxyz(0), pose.quaternion_wxyz(1), pose.quaternion_wxyz(2),
                                    pose.quaternion_wxyz(3))
                     .normalized()
                     .toRotationMatrix();
  }
  return X;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string PoseText(const Eigen::Isometry3d& X_WT) {
  const Eigen::Vector3d p = 1e3 * X_WT.translation();
  const Eigen::Vector3d x_T_W = X_WT.linear().col(0);
  return absl::StrFormat("[%.1f, %.1f, %.1f] mm, TCP +X at %.1f deg", p.x(), p.y(), p.z(),
                         std::atan2(x_T_W.y(), x_T_W.x()) * 180.0 / M_PI);
}

// "tilt 30, cloud_collision 12": the reply's rejections counted by reason, most frequent first.
std::string RejectionCounts(const v1::PlanPicksResponse& reply) {
  std::map<std::string, int> counts;
  for (const v1::Rejection& r : reply.rejections()) {
    std::string name = v1::RejectionReason_Name(r.reason());
    if (name.rfind("REJECTION_REASON_", 0) == 0) name = name.substr(17);
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    ++counts[name];
  }
  std::vector<std::pair<std::string, int>> sorted(counts.begin(), counts.end());
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<std::string> parts;
  for (const auto& [name, n] : sorted) parts.push_back(absl::StrCat(name, " ", n));
  return absl::StrJoin(parts, ", ");
}

}  // namespace

const char* StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kBeltEmpty: return "belt_empty";
    case StopReason::kNothingPickable: return "nothing_pickable";
    case StopReason::kReplayFinished: return "replay_finished";
    case StopReason::kMaxCycles: return "max_cycles";
    case StopReason::kTooManyFailedGrasps: return "too_many_failed_grasps";
    case StopReason::kRobotError: return "robot_error";
    case StopReason::kVisionError: return "vision_error";
    case StopReason::kSensorError: return "sensor_error";
  }
  return "?";
}

bool IsErrorStop(StopReason reason) {
  return reason != StopReason::kBeltEmpty && reason != StopReason::kReplayFinished && reason != StopReason::kMaxCycles;
}

CellRunSummary RunCellLoop(const CellLoopOptions& options, client::Client& vision, SensorSource& sensor,
                           RobotDriver& robot, std::ostream& out) {
  CellRunSummary summary;
  const auto t_run = Clock::now();
  double vision_ms_sum = 0;
  const auto stop = [&](StopReason reason, std::string message) {
    summary.stop = reason;
    summary.message = std::move(message);
  };
  out << "binpick-cell: " << options.cell << ", sensor " << sensor.Describe() << ", robot " << robot.Name() << "\n";
  bool stopped = false;
  const auto robot_failed = [&](const std::string& step, const absl::Status& s) {
    stop(StopReason::kRobotError, absl::StrCat("robot error during ", step, ": ", s.ToString(),
                                               " -- no further moves; check the cell before restarting"));
    stopped = true;
  };
  bool suction = options.suction;
  if (options.gripper_kind_from_server) {
    // The gripper's kind decides close/open or suction on/off: a cup driven with close/open would hold nothing.
    std::string gripper = options.gripper;
    grpc::Status rpc;
    if (gripper.empty()) {
      v1::GetCellRequest request;
      request.set_name(options.cell);
      v1::Cell cell;
      rpc = vision.cells().GetCell(vision.NewContext().get(), request, &cell);
      gripper = cell.default_gripper();
    }
    v1::Gripper g;
    if (rpc.ok() && !gripper.empty()) {
      v1::GetGripperRequest request;
      request.set_name(gripper);
      rpc = vision.grippers().GetGripper(vision.NewContext().get(), request, &g);
    }
    if (rpc.ok() && !gripper.empty()) {
      suction = g.kind() == v1::GRIPPER_KIND_VACUUM;
      out << "binpick-cell: gripper " << gripper << " is " << (suction ? "vacuum (suction on/off)" : "parallel (close/open)")
          << "\n";
    } else {
      out << "binpick-cell: could not read the gripper's kind (" << (rpc.ok() ? "no gripper" : rpc.error_message())
          << "); using " << (suction ? "suction on/off" : "close/open") << "\n";
    }
  }
  if (absl::Status s = robot.Connect(); !s.ok()) {
    robot_failed("connect", s);
  } else if (absl::Status g = robot.Gripper(suction ? GripperCommand::kSuctionOff : GripperCommand::kOpen);
             !g.ok()) {
    robot_failed("initial gripper open", g);
  }
  int empty_in_a_row = 0, no_parts_in_a_row = 0, failed_in_a_row = 0, shakes_in_a_row = 0;
  while (!stopped) {
    if (options.max_cycles > 0 && summary.cycles >= options.max_cycles) {
      stop(StopReason::kMaxCycles, absl::StrCat("reached max_cycles = ", options.max_cycles));
      break;
    }
    const auto t0 = Clock::now();
    absl::StatusOr<std::optional<SensorFrame>> frame = sensor.Next();
    if (!frame.ok()) {
      stop(StopReason::kSensorError, "sensor error: " + frame.status().ToString());
      break;
    }
    if (!frame->has_value()) {
      stop(StopReason::kReplayFinished, "no more recorded images");
      break;
    }
    CycleRecord record;
    record.cycle = ++summary.cycles;
    v1::PlanPicksRequest request;
    request.set_cell(options.cell);
    request.set_part(options.part);
    request.set_gripper(options.gripper);
    if ((*frame)->depth) {
      // The 3D path, as `binpick pick --depth --intrinsics` sends it: 16-bit PNG + pinhole intrinsics.
      v1::DepthImage* depth = request.mutable_depth_image();
      depth->set_data(std::move((*frame)->data));
      depth->set_fx_px((*frame)->fx_px);
      depth->set_fy_px((*frame)->fy_px);
      depth->set_cx_px((*frame)->cx_px);
      depth->set_cy_px((*frame)->cy_px);
      depth->set_depth_scale_m((*frame)->depth_scale_m);
    } else {
      v1::Image* image = request.mutable_image();
      image->set_data(std::move((*frame)->data));
      if ((*frame)->raw_gray8) {
        image->set_encoding(v1::IMAGE_ENCODING_GRAY8);
        image->set_width_px((*frame)->width_px);
        image->set_height_px((*frame)->height_px);
      }
    }
    v1::PlanPicksResponse reply;
    const auto t_vision = Clock::now();
    std::unique_ptr<grpc::ClientContext> context = vision.NewContext();
    context->set_deadline(std::chrono::system_clock::now() + options.rpc_timeout);
    const grpc::Status rpc = vision.picks().PlanPicks(context.get(), request, &reply);
    record.vision_ms = MsSince(t_vision);
    vision_ms_sum += record.vision_ms;
    if (!rpc.ok()) {
      record.outcome = "vision_error";
      record.total_ms = MsSince(t0);
      summary.records.push_back(record);
      out << absl::StrFormat("cycle %d: %s: PlanPicks failed: code %d %s (vision %.1f ms)\n", record.cycle,
                             (*frame)->label, static_cast<int>(rpc.error_code()), rpc.error_message(),
                             record.vision_ms);
      stop(StopReason::kVisionError, absl::StrCat("vision call failed (gRPC code ", static_cast<int>(rpc.error_code()),
                                                  "): ", rpc.error_message(), " -- robot left where it was"));
      break;
    }
    if (options.on_reply) options.on_reply(record.cycle, reply);
    if (reply.grasps_size() == 0) {
      ++summary.empty_scans;
      ++empty_in_a_row;
      const bool no_parts = reply.status() == v1::PICK_STATUS_NO_PARTS;
      no_parts_in_a_row = no_parts ? no_parts_in_a_row + 1 : 0;
      record.outcome = no_parts ? "no_parts"
                       : reply.status() == v1::PICK_STATUS_POOR_IMAGE ? "poor_image"
                                                                      : "not_pickable";
      record.total_ms = MsSince(t0);
      summary.records.push_back(record);
      const std::string why = RejectionCounts(reply);
      out << absl::StrFormat("cycle %d: %s: %s (%d detections, %d rejected%s); vision %.1f ms, total %.1f ms\n",
                             record.cycle, (*frame)->label, record.outcome, reply.detections_size(),
                             reply.rejections_size(), why.empty() ? "" : ": " + why, record.vision_ms,
                             record.total_ms);
      if (empty_in_a_row >= options.max_empty_scans) {
        if (no_parts_in_a_row == empty_in_a_row) {
          stop(StopReason::kBeltEmpty, absl::StrCat("no parts in ", empty_in_a_row, " scans in a row: belt/bin empty"));
          break;
        }
        const std::string why =
            absl::StrCat("no grasp in ", empty_in_a_row, " scans in a row (last: ", record.outcome, ")");
        if (shakes_in_a_row >= options.max_shakes) {
          stop(StopReason::kNothingPickable,
               options.max_shakes == 0
                   ? why
                   : absl::StrCat(why, " after ", shakes_in_a_row, " shakes in a row (max_shakes ", options.max_shakes,
                                  ")"));
          break;
        }
        // Parts are there but none can be taken: shake the bin so they come to lie differently, and look again.
        const auto t_shake = Clock::now();
        const absl::Status shaken = sensor.Shake();
        if (absl::IsUnimplemented(shaken)) {
          stop(StopReason::kNothingPickable,
               absl::StrCat(why, "; max_shakes is ", options.max_shakes, " but the sensor source cannot shake the bin (",
                            shaken.message(), ")"));
          break;
        }
        if (!shaken.ok()) {
          stop(StopReason::kSensorError, "bin shake failed: " + shaken.ToString());
          break;
        }
        ++summary.shakes;
        ++shakes_in_a_row;
        out << absl::StrFormat("cycle %d: %s; shake %d (%d in a row, max_shakes %d): %s in %.1f ms\n", record.cycle,
                               why, summary.shakes, shakes_in_a_row, options.max_shakes, sensor.LastShake(),
                               MsSince(t_shake));
        empty_in_a_row = no_parts_in_a_row = 0;
      }
      continue;
    }
    empty_in_a_row = no_parts_in_a_row = 0;
    // The grasps of this reply, one after the other: the first in rank order, then (picks_per_scan > 1) the best
    // one on another detection that the reply says stays valid after every pick made from this scan so far.
    std::vector<int> picked_detections;
    const int picks_wanted = std::max(1, options.picks_per_scan);
    for (int pick = 1; pick <= picks_wanted && !stopped; ++pick) {
      const v1::Grasp* chosen = nullptr;
      for (const v1::Grasp& g : reply.grasps()) {
        if (std::find(picked_detections.begin(), picked_detections.end(), g.detection_id()) !=
            picked_detections.end()) {
          continue;
        }
        bool independent = true;
        for (int d : picked_detections) {
          independent &= std::find(g.independent_of_detections().begin(), g.independent_of_detections().end(), d) !=
                         g.independent_of_detections().end();
        }
        if (independent) {
          chosen = &g;
          break;
        }
      }
      if (chosen == nullptr) {
        out << absl::StrFormat("cycle %d: no further grasp independent of detection(s) %s: scanning again\n",
                               record.cycle, absl::StrJoin(picked_detections, ", "));
        break;
      }
      const v1::Grasp& best = *chosen;
      const auto t_pick = Clock::now();
      if (pick > 1) {
        record = CycleRecord();
        record.cycle = summary.cycles;
      }
      record.pick_in_scan = pick;
      record.detection_id = best.detection_id();
      record.grasp_point = best.grasp_point();
      record.independent_of_detections.assign(best.independent_of_detections().begin(),
                                              best.independent_of_detections().end());
      picked_detections.push_back(best.detection_id());
      const Eigen::Isometry3d X_WT = ToIsometry(best.x_wt());
      record.X_WT = X_WT;
      // Pre-grasp: backed off along the approach axis (TCP +Z) so the last move is straight in.
      const Eigen::Isometry3d X_WT_pre = X_WT * Eigen::Translation3d(0, 0, -options.pre_grasp_offset_m);
      const Eigen::Isometry3d X_WT_retreat = Eigen::Translation3d(0, 0, options.retreat_height_m) * X_WT;
      const Eigen::Isometry3d X_WT_above_place =
          Eigen::Translation3d(0, 0, options.retreat_height_m) * options.X_W_place;
      const auto t_robot = Clock::now();
      std::string step;
      absl::Status s;
      const auto run = [&](const std::string& name, const std::function<absl::Status()>& command) {
        if (!s.ok()) return;
        step = name;
        s = command();
      };
      run("move to pre-grasp", [&] { return robot.MoveJ(X_WT_pre, options.approach_speed); });
      run("move to grasp", [&] { return robot.MoveL(X_WT, options.contact_speed); });
      run("gripper close", [&] {
        return robot.Gripper(suction ? GripperCommand::kSuctionOn : GripperCommand::kClose);
      });
      run("retreat", [&] { return robot.MoveL(X_WT_retreat, options.approach_speed); });
      const bool empty = s.ok() && robot.Status().hold == HoldState::kEmpty;
      if (!empty) {
        run("move above place", [&] { return robot.MoveJ(X_WT_above_place, options.approach_speed); });
        run("move to place", [&] { return robot.MoveL(options.X_W_place, options.contact_speed); });
      }
      run("gripper open", [&] {
        return robot.Gripper(suction ? GripperCommand::kSuctionOff : GripperCommand::kOpen);
      });
      if (!empty) run("leave place", [&] { return robot.MoveL(X_WT_above_place, options.approach_speed); });
      const double robot_ms = MsSince(t_robot);
      record.total_ms = MsSince(pick == 1 ? t0 : t_pick);
      const std::string pick_text = picks_wanted > 1 ? absl::StrFormat(" pick %d/%d", pick, picks_wanted) : "";
      if (!s.ok()) {
        record.outcome = "robot_error";
        summary.records.push_back(record);
        out << absl::StrFormat("cycle %d%s: %s: grasp %s at %s; ROBOT ERROR during %s: %s\n", record.cycle,
                               pick_text, (*frame)->label, best.grasp_point(), PoseText(X_WT), step, s.ToString());
        robot_failed(step, s);
        break;
      }
      if (empty) {
        record.outcome = "grasp_failed";
        ++summary.failed_grasps;
        ++failed_in_a_row;
      } else {
        record.outcome = "picked";
        ++summary.picks;
        failed_in_a_row = 0;
        shakes_in_a_row = 0;
      }
      summary.records.push_back(record);
      out << absl::StrFormat("cycle %d%s: %s: %s %s (detection %d, score %.3f, rank %d of %d grasps) at %s; vision "
                             "%.1f ms, robot %.1f ms, total %.1f ms\n",
                             record.cycle, pick_text, (*frame)->label, record.outcome, best.grasp_point(),
                             best.detection_id(), best.score(), best.rank(), reply.grasps_size(), PoseText(X_WT),
                             record.vision_ms, robot_ms, record.total_ms);
      if (options.report_outcomes) {
        v1::ReportPickOutcomeRequest report;
        report.set_cell(options.cell);
        report.set_part(reply.part().empty() ? options.part : reply.part());
        report.set_grasp_point(best.grasp_point());
        *report.mutable_x_wt() = best.x_wt();
        report.set_success(!empty);
        if (empty) report.set_reason("empty gripper after closing");
        v1::ReportPickOutcomeResponse ack;
        std::unique_ptr<grpc::ClientContext> report_context = vision.NewContext();
        report_context->set_deadline(std::chrono::system_clock::now() + options.rpc_timeout);
        const grpc::Status reported = vision.picks().ReportPickOutcome(report_context.get(), report, &ack);
        if (!reported.ok()) {
          ++summary.report_errors;
          out << absl::StrFormat("cycle %d%s: ReportPickOutcome failed: code %d %s (the loop goes on)\n",
                                 record.cycle, pick_text, static_cast<int>(reported.error_code()),
                                 reported.error_message());
        }
      }
      if (failed_in_a_row >= options.max_failed_grasps_in_a_row) {
        stop(StopReason::kTooManyFailedGrasps,
             absl::StrCat(failed_in_a_row, " grasps in a row held nothing: check the gripper and the calibration"));
        stopped = true;
        break;
      }
      if (empty) break;  // the scene may have moved: look again before the next grasp
    }
    if (stopped) break;
  }
  std::vector<double> vision_ms, total_ms;
  for (const CycleRecord& r : summary.records) {
    if (r.outcome != "picked" && r.outcome != "grasp_failed") continue;
    vision_ms.push_back(r.vision_ms);
    total_ms.push_back(r.total_ms);
  }
  if (!vision_ms.empty()) {
    summary.vision_ms_median = Median(vision_ms);
    summary.total_ms_median = Median(total_ms);
    summary.vision_ms_mean = std::accumulate(vision_ms.begin(), vision_ms.end(), 0.0) / vision_ms.size();
    summary.total_ms_mean = std::accumulate(total_ms.begin(), total_ms.end(), 0.0) / total_ms.size();
  }
  summary.run_ms = MsSince(t_run);
  if (summary.picks > 0) {
    summary.vision_ms_per_pick = vision_ms_sum / summary.picks;
    summary.total_ms_per_pick = summary.run_ms / summary.picks;
  }
  out << absl::StrFormat(
      "summary: stopped: %s (%s); %d scans, %d picks, %d failed grasps, %d scans without a grasp, %d shakes "
      "(picks_per_scan %d); per executed grasp: vision median %.1f ms (mean %.1f), total median %.1f ms (mean "
      "%.1f); per pick over the run: vision %.1f ms, total %.1f ms (run %.0f ms)%s\n",
      StopReasonName(summary.stop), summary.message, summary.cycles, summary.picks, summary.failed_grasps,
      summary.empty_scans, summary.shakes, std::max(1, options.picks_per_scan), summary.vision_ms_median, summary.vision_ms_mean,
      summary.total_ms_median, summary.total_ms_mean, summary.vision_ms_per_pick, summary.total_ms_per_pick,
      summary.run_ms,
      summary.report_errors > 0 ? absl::StrCat("; ", summary.report_errors, " outcome reports failed") : "");
  return summary;
}

// ---------------------------------------------------------------------------------------------------------------
// Configuration.

namespace {

absl::Status Bad(const std::string& field, const std::string& what) {
  return absl::InvalidArgumentError("config: " + field + ": " + what);
}

absl::StatusOr<Eigen::Isometry3d> PoseFromJson(const nlohmann::json& j, const std::string& field) {
  if (!j.is_object() || !j.contains("position_m")) {
    return Bad(field, "must be {\"position_m\":[x,y,z],\"quaternion_wxyz\":[w,x,y,z]}");
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const nlohmann::json& p = j["position_m"];
  if (!p.is_array() || p.size() != 3) return Bad(field + ".position_m", "needs 3 numbers");
  for (int i = 0; i < 3; ++i) {
    if (!p[i].is_number()) return Bad(field + ".position_m", "needs 3 numbers");
    X.translation()(i) = p[i].get<double>();
  }
  if (j.contains("quaternion_wxyz")) {
    const nlohmann::json& q = j["quaternion_wxyz"];
    if (!q.is_array() || q.size() != 4) return Bad(field + ".quaternion_wxyz", "needs 4 numbers");
    double v[4];
    for (int i = 0; i < 4; ++i) {
      if (!q[i].is_number()) return Bad(field + ".quaternion_wxyz", "needs 4 numbers");
      v[i] = q[i].get<double>();
    }
    const Eigen::Quaterniond quat(v[0], v[1], v[2], v[3]);
    if (std::abs(quat.norm() - 1.0) > 1e-3) return Bad(field + ".quaternion_wxyz", "must have norm 1");
    X.linear() = quat.normalized().toRotationMatrix();
  }
  return X;
}

template <typename T>
absl::Status Read(const nlohmann::json& j, const std::string& key, T* value, const std::string& where) {
  if (!j.contains(key)) return absl::OkStatus();
  try {
    *value = j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    return Bad(where + key, "has the wrong type");
  }
  return absl::OkStatus();
}

std::string Resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || std::filesystem::path(path).is_absolute() || base_dir.empty()) return path;
  return (std::filesystem::path(base_dir) / path).string();
}

absl::Status ReadSpeed(const nlohmann::json& j, MotionSpeed* speed, const std::string& where) {
  if (!j.is_object()) return Bad(where, "must be an object");
  for (auto [key, field] : {std::pair<const char*, double*>{"linear_m_per_s", &speed->linear_m_per_s},
                            {"linear_m_per_s2", &speed->linear_m_per_s2},
                            {"joint_rad_per_s", &speed->joint_rad_per_s},
                            {"joint_rad_per_s2", &speed->joint_rad_per_s2}}) {
    if (auto s = Read(j, key, field, where + "."); !s.ok()) return s;
    if (!(*field > 0)) return Bad(where + "." + key, "must be > 0");
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CellConfig> ParseCellConfig(const nlohmann::json& j, const std::string& base_dir) {
  if (!j.is_object()) return Bad("top level", "must be a JSON object");
  CellConfig c;
  std::string token_file;
  double rpc_timeout_s = 10.0;
  std::string gripper_kind = "parallel";
  c.loop.gripper_kind_from_server = !j.contains("gripper_kind");
  for (absl::Status s : {Read(j, "server", &c.server.address, ""), Read(j, "token", &c.server.token, ""),
                         Read(j, "token_file", &token_file, ""), Read(j, "cell", &c.loop.cell, ""),
                         Read(j, "part", &c.loop.part, ""), Read(j, "gripper", &c.loop.gripper, ""),
                         Read(j, "gripper_kind", &gripper_kind, ""),
                         Read(j, "pre_grasp_offset_m", &c.loop.pre_grasp_offset_m, ""),
                         Read(j, "retreat_height_m", &c.loop.retreat_height_m, ""),
                         Read(j, "max_cycles", &c.loop.max_cycles, ""),
                         Read(j, "picks_per_scan", &c.loop.picks_per_scan, ""),
                         Read(j, "report_outcomes", &c.loop.report_outcomes, ""),
                         Read(j, "max_empty_scans", &c.loop.max_empty_scans, ""),
                         Read(j, "max_shakes", &c.loop.max_shakes, ""),
                         Read(j, "max_failed_grasps_in_a_row", &c.loop.max_failed_grasps_in_a_row, ""),
                         Read(j, "rpc_timeout_s", &rpc_timeout_s, "")}) {
    if (!s.ok()) return s;
  }
  if (c.loop.cell.rfind("cells/", 0) != 0) return Bad("cell", "must be \"cells/{cell}\"");
  if (!c.loop.part.empty() && c.loop.part.rfind("parts/", 0) != 0) return Bad("part", "must be \"parts/{part}\"");
  if (!c.loop.gripper.empty() && c.loop.gripper.rfind("grippers/", 0) != 0) {
    return Bad("gripper", "must be \"grippers/{gripper}\"");
  }
  if (gripper_kind != "parallel" && gripper_kind != "vacuum") return Bad("gripper_kind", "parallel or vacuum");
  c.loop.suction = gripper_kind == "vacuum";
  if (!token_file.empty()) {
    std::ifstream in(Resolve(base_dir, token_file));
    if (!(in >> c.server.token)) return Bad("token_file", "cannot read " + Resolve(base_dir, token_file));
  }
  if (!(c.loop.pre_grasp_offset_m >= 0) || !(c.loop.retreat_height_m >= 0)) {
    return Bad("pre_grasp_offset_m/retreat_height_m", "must be >= 0");
  }
  if (c.loop.max_cycles < 0 || c.loop.max_empty_scans < 1 || c.loop.max_failed_grasps_in_a_row < 1) {
    return Bad("max_cycles/max_empty_scans/max_failed_grasps_in_a_row", "must be >= 0 / >= 1 / >= 1");
  }
  if (c.loop.picks_per_scan < 1) return Bad("picks_per_scan", "must be >= 1 (grasps taken from one scan)");
  if (c.loop.max_shakes < 0) return Bad("max_shakes", "must be >= 0 (0 = never shake the bin)");
  if (!(rpc_timeout_s > 0)) return Bad("rpc_timeout_s", "must be > 0");
  c.loop.rpc_timeout = std::chrono::milliseconds(static_cast<int64_t>(1e3 * rpc_timeout_s));
  c.server.timeout = c.loop.rpc_timeout;
  if (!j.contains("place_X_WT")) return Bad("place_X_WT", "is required (TCP pose where parts are released)");
  absl::StatusOr<Eigen::Isometry3d> place = PoseFromJson(j["place_X_WT"], "place_X_WT");
  if (!place.ok()) return place.status();
  c.loop.X_W_place = *place;
  if (j.contains("approach_speed")) {
    if (auto s = ReadSpeed(j["approach_speed"], &c.loop.approach_speed, "approach_speed"); !s.ok()) return s;
  }
  if (j.contains("contact_speed")) {
    if (auto s = ReadSpeed(j["contact_speed"], &c.loop.contact_speed, "contact_speed"); !s.ok()) return s;
  }
  if (!j.contains("sensor") || !j["sensor"].is_object()) return Bad("sensor", "is required (an object with kind)");
  if (!j.contains("robot") || !j["robot"].is_object()) return Bad("robot", "is required (an object with kind)");
  c.sensor = j["sensor"];
  c.robot = j["robot"];
  for (const char* key : {"path", "mesh", "intrinsics", "record_dir"}) {
    if (c.sensor.contains(key) && c.sensor[key].is_string()) {
      c.sensor[key] = Resolve(base_dir, c.sensor[key].get<std::string>());
    }
  }
  if (c.sensor.contains("files") && c.sensor["files"].is_array()) {
    for (nlohmann::json& f : c.sensor["files"]) {
      if (f.is_string()) f = Resolve(base_dir, f.get<std::string>());
    }
  }
  return c;
}

absl::StatusOr<CellRig> BuildCellRig(const CellConfig& config) {
  CellRig rig;
  const nlohmann::json& sj = config.sensor;
  const std::string sensor_kind = sj.value("kind", "");
  if (sensor_kind == "folder" || sensor_kind == "depth_folder") {
    // Replay: a folder (name order) or a list of files; depth_folder sends 16-bit PNGs as depth images.
    const bool depth = sensor_kind == "depth_folder";
    std::string path, intrinsics;
    std::vector<std::string> files;
    for (absl::Status s : {Read(sj, "path", &path, "sensor."), Read(sj, "files", &files, "sensor."),
                           Read(sj, "intrinsics", &intrinsics, "sensor.")}) {
      if (!s.ok()) return s;
    }
    if (path.empty() == files.empty()) return Bad("sensor", "give exactly one of path (a folder) or files (a list)");
    absl::StatusOr<std::unique_ptr<FolderReplaySource>> f =
        files.empty() ? FolderReplaySource::Open(path, depth, intrinsics)
                      : FolderReplaySource::OpenFiles(files, depth, intrinsics);
    if (!f.ok()) return f.status();
    rig.sensor = std::move(*f);
  } else if (sensor_kind == "synthetic_bin") {
    SyntheticBinOptions o;
    std::string units = "mm";
    int seed = static_cast<int>(o.seed);
    std::vector<double> inner = {o.bin_inner_size_m.x(), o.bin_inner_size_m.y(), o.bin_inner_size_m.z()};
    double settle_tilt_deg = o.settle_tilt_max_rad * 180.0 / M_PI;
    for (absl::Status s : {Read(sj, "mesh", &o.mesh_path, "sensor."), Read(sj, "units", &units, "sensor."),
                           Read(sj, "settle_tilt_deg", &settle_tilt_deg, "sensor."),
                           Read(sj, "parts", &o.parts, "sensor."), Read(sj, "seed", &seed, "sensor."),
                           Read(sj, "grasp_tolerance_m", &o.grasp_tolerance_m, "sensor."),
                           Read(sj, "bin_inner_size_m", &inner, "sensor."),
                           Read(sj, "bin_wall_thickness_m", &o.bin_wall_thickness_m, "sensor."),
                           Read(sj, "record_dir", &o.record_dir, "sensor."),
                           Read(sj, "resettle", &o.resettle, "sensor.")}) {
      if (!s.ok()) return s;
    }
    if (o.mesh_path.empty()) return Bad("sensor.mesh", "is required (the part mesh the bin is filled with)");
    if (!(settle_tilt_deg <= 90.0)) return Bad("sensor.settle_tilt_deg", "<= 90 (negative: unsettled, random drops)");
    o.settle_tilt_max_rad = settle_tilt_deg * M_PI / 180.0;
    if (units == "mm") o.metres_per_unit = 1e-3;
    else if (units == "m") o.metres_per_unit = 1.0;
    else return Bad("sensor.units", "mm or m");
    if (inner.size() != 3 || !(inner[0] > 0 && inner[1] > 0 && inner[2] > 0)) {
      return Bad("sensor.bin_inner_size_m", "needs 3 numbers > 0 (x, y, wall height in metres)");
    }
    o.bin_inner_size_m = Eigen::Vector3d(inner[0], inner[1], inner[2]);
    if (sj.contains("X_WB")) {
      absl::StatusOr<Eigen::Isometry3d> X_WB = PoseFromJson(sj["X_WB"], "sensor.X_WB");
      if (!X_WB.ok()) return X_WB.status();
      o.X_WB = *X_WB;
    }
    o.seed = static_cast<uint32_t>(seed);
    if (!o.record_dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(o.record_dir, ec);
      if (ec) return Bad("sensor.record_dir", "cannot be created: " + ec.message());
    }
    absl::StatusOr<std::unique_ptr<SyntheticBinSource>> b = SyntheticBinSource::Create(o);
    if (!b.ok()) return b.status();
    rig.bin = b->get();
    rig.sensor = std::move(*b);
  } else if (sensor_kind == "synthetic_belt") {
    SyntheticBeltOptions o;
    std::string time = "day";
    int seed = static_cast<int>(o.seed);
    for (absl::Status s : {Read(sj, "shape", &o.shape, "sensor."), Read(sj, "parts", &o.total_parts, "sensor."),
                           Read(sj, "max_on_belt", &o.max_on_belt, "sensor."), Read(sj, "lamps", &o.lamps, "sensor."),
                           Read(sj, "time", &time, "sensor."), Read(sj, "seed", &seed, "sensor.")}) {
      if (!s.ok()) return s;
    }
    o.seed = static_cast<uint32_t>(seed);
    if (time == "day") o.time_of_day = TimeOfDay::kDay;
    else if (time == "noon") o.time_of_day = TimeOfDay::kNoon;
    else if (time == "night") o.time_of_day = TimeOfDay::kNight;
    else return Bad("sensor.time", "day, noon or night");
    absl::StatusOr<std::unique_ptr<SyntheticBeltSource>> b = SyntheticBeltSource::Create(o);
    if (!b.ok()) return b.status();
    rig.belt = b->get();
    rig.sensor = std::move(*b);
  } else {
    return Bad("sensor.kind", "folder, depth_folder, synthetic_belt or synthetic_bin");
  }

  const nlohmann::json& rj = config.robot;
  const std::string robot_kind = rj.value("kind", "");
  if (robot_kind == "simulated") {
    SimulatedRobotOptions o;
    std::vector<int> fail;
    for (absl::Status s : {Read(rj, "fail_grasps", &fail, "robot."),
                           Read(rj, "fault_at_command", &o.fault_at_command, "robot.")}) {
      if (!s.ok()) return s;
    }
    o.fail_grasps.insert(fail.begin(), fail.end());
    auto robot = std::make_unique<SimulatedRobot>(o);
    rig.simulated = robot.get();
    if (rig.belt != nullptr) {
      SyntheticBeltSource* belt = rig.belt;
      robot->SetWorld([belt](const Eigen::Isometry3d& X_WT) { return belt->TryGrasp(X_WT); },
                      [belt](const Eigen::Isometry3d& X_WT) { belt->Release(X_WT); });
    } else if (rig.bin != nullptr) {
      SyntheticBinSource* bin = rig.bin;
      robot->SetWorld([bin](const Eigen::Isometry3d& X_WT) { return bin->TryGrasp(X_WT); },
                      [bin](const Eigen::Isometry3d& X_WT) { bin->Release(X_WT); });
    }
    rig.robot = std::move(robot);
  } else if (robot_kind == "ur") {
    UrScriptDriverOptions o;
    std::string completion = "callback";
    double timeout_s = 30, margin_s = 0.5;
    for (absl::Status s :
         {Read(rj, "host", &o.host, "robot."), Read(rj, "port", &o.port, "robot."),
          Read(rj, "completion", &completion, "robot."), Read(rj, "callback_host", &o.callback_host, "robot."),
          Read(rj, "callback_bind", &o.callback_bind, "robot."), Read(rj, "callback_port", &o.callback_port, "robot."),
          Read(rj, "command_timeout_s", &timeout_s, "robot."), Read(rj, "timed_margin_s", &margin_s, "robot."),
          Read(rj, "gripper_output", &o.gripper_output, "robot."),
          Read(rj, "gripper_close_level", &o.gripper_close_level, "robot."),
          Read(rj, "suction_output", &o.suction_output, "robot."),
          Read(rj, "gripper_settle_s", &o.gripper_settle_s, "robot.")}) {
      if (!s.ok()) return s;
    }
    if (completion == "callback") o.completion = UrScriptDriverOptions::Completion::kCallback;
    else if (completion == "timed") o.completion = UrScriptDriverOptions::Completion::kTimed;
    else return Bad("robot.completion", "callback or timed");
    if (!(timeout_s > 0)) return Bad("robot.command_timeout_s", "must be > 0");
    o.command_timeout = std::chrono::milliseconds(static_cast<int64_t>(1e3 * timeout_s));
    o.timed_margin = std::chrono::milliseconds(static_cast<int64_t>(1e3 * margin_s));
    rig.robot = std::make_unique<UrScriptDriver>(o);
  } else if (robot_kind == "tcp_line") {
    TcpLineDriverOptions o;
    std::string convention = "mitsubishi";
    double timeout_s = 10;
    for (absl::Status s :
         {Read(rj, "host", &o.host, "robot."), Read(rj, "port", &o.port, "robot."),
          Read(rj, "convention", &convention, "robot."), Read(rj, "ack_timeout_s", &timeout_s, "robot."),
          Read(rj, "move_l_frame", &o.move_l_frame, "robot."), Read(rj, "move_j_frame", &o.move_j_frame, "robot."),
          Read(rj, "gripper_frame", &o.gripper_frame, "robot."), Read(rj, "wait_frame", &o.wait_frame, "robot."),
          Read(rj, "open_word", &o.open_word, "robot."), Read(rj, "close_word", &o.close_word, "robot."),
          Read(rj, "suction_on_word", &o.suction_on_word, "robot."),
          Read(rj, "suction_off_word", &o.suction_off_word, "robot."), Read(rj, "ok_reply", &o.ok_reply, "robot."),
          Read(rj, "error_prefix", &o.error_prefix, "robot."),
          Read(rj, "max_speed_mm_s", &o.max_speed_mm_s, "robot.")}) {
      if (!s.ok()) return s;
    }
    absl::StatusOr<RotationConvention> conv = ParseRotationConvention(convention);
    if (!conv.ok()) return Bad("robot.convention", std::string(conv.status().message()));
    o.convention = *conv;
    if (!(timeout_s > 0)) return Bad("robot.ack_timeout_s", "must be > 0");
    o.ack_timeout = std::chrono::milliseconds(static_cast<int64_t>(1e3 * timeout_s));
    rig.robot = std::make_unique<TcpLineDriver>(o);
  } else {
    return Bad("robot.kind", "simulated, ur or tcp_line");
  }
  return rig;
}

}  // namespace binpick::cell
