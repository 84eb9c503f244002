#include "clients/cell/cell_loop.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "clients/cell/cell_report.h"
#include "clients/cell/grasp_choice.h"
#include "clients/cell/gripper_kind_lookup.h"
#include "clients/cell/pick_motion.h"
#include "clients/cell/proto_convert.h"
#include "engine/common/stopwatch.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;

// The 2D path's part-like rejections (issue 17) say what a loop should do: an unknown object on the belt needs an
// operator (no shake moves it away for good); touching or overlapping parts and partial views are shaken apart or
// into view like any other unpickable parts. The first UNKNOWN_OBJECT message, or empty.
std::string UnknownObjectMessage(const v1::PlanPicksResponse& reply) {
  for (const v1::Rejection& r : reply.rejections()) {
    if (r.reason() == v1::REJECTION_REASON_UNKNOWN_OBJECT) return r.message();
  }
  return "";
}

// One run of the loop: the state that decides what comes next (the counts of scans without a grasp, of failed
// grasps and of shakes in a row), the summary it fills and the report it writes. Each scan goes acquire ->
// recognise -> choose -> move -> report (Scan); Stop ends the run.
class CellLoop {
 public:
  CellLoop(const CellLoopOptions& options, client::Client& vision, SensorSource& sensor, RobotDriver& robot,
           std::ostream& out)
      : options_(options), vision_(vision), sensor_(sensor), robot_(robot), report_(out, options.picks_per_scan),
        suction_(options.suction), report_id_prefix_(NewRunId()) {}

  CellRunSummary Run();

 private:
  void Stop(StopReason reason, std::string message);
  void StopOnRobotError(const std::string& step, const absl::Status& status);
  // A context for one call to binpickd with the loop's deadline.
  std::unique_ptr<grpc::ClientContext> CallContext() const;
  // The gripper's kind decides close/open or suction on/off: a cup driven with close/open would hold nothing.
  void LearnGripperKind();
  void PrepareRobot();
  void Scan();
  // Eye-in-hand: moves the robot to the scan's station and returns the flange pose the driver measures there;
  // nullopt with a fixed sensor (no station) or when the loop stopped (a refused or failed move, no pose).
  std::optional<Eigen::Isometry3d> GoToScanStation(int scan);
  // PlanPicks for the acquired frame (with the flange pose at capture when the sensor rides on the flange);
  // nullopt (and the loop stopped) when the call failed.
  std::optional<v1::PlanPicksResponse> Recognise(SensorFrame&& frame, const std::optional<Eigen::Isometry3d>& X_WE,
                                                 const std::string& label, CycleRecord& record,
                                                 StageClock::time_point t_scan);
  void ScanWithoutGrasp(const v1::PlanPicksResponse& reply, const std::string& label, CycleRecord& record,
                        StageClock::time_point t_scan);
  void SearchCut(CycleRecord& record, const std::string& label, const v1::PlanPicksResponse& reply,
                 StageClock::time_point t_scan);
  void ShakeBin(int cycle, const std::string& why);
  void PickFromReply(const v1::PlanPicksResponse& reply, const std::string& label, const CycleRecord& scan_record,
                     StageClock::time_point t_scan);
  // The grasp's X_WT when its whole pick motion passes the move check; InvalidArgument "move refused: ..." else.
  absl::StatusOr<Eigen::Isometry3d> CheckedGraspPose(const v1::Grasp& grasp) const;
  // A grasp not attempted because its motion was refused: recorded, counted, logged and reported to the server as
  // NOT_ATTEMPTED (unless report_outcomes is off); the loop goes on.
  void RefuseGrasp(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const std::string& label, int cycle,
                   const absl::Status& why);
  // Every grasp of a reply was refused: max_empty_scans such scans in a row stop the loop (nothing_pickable, no
  // shake).
  void EveryGraspRefused(int cycle, int refused);
  // Moves the robot through `grasp` (TCP pose X_WT, checked), records and reports it; false when the loop must scan
  // again or stops.
  bool TakeGrasp(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const Eigen::Isometry3d& X_WT,
                 const std::string& label, StageClock::time_point t_start, CycleRecord& record);
  // The robot link dropped: waits the backoff and re-opens it, while max_reconnects allows; true when it is open.
  bool Relink();
  void CountOutcome(bool held_nothing, CycleRecord& record);
  void SendReport(const v1::ReportPickOutcomeRequest& report, const CycleRecord& record);

  // 128 random bits in hex, drawn once per run: with a counter the report_id of every ReportPickOutcome, unique
  // across runs and restarts of the loop (an id, not a decision: std::random_device, not a seeded generator).
  static std::string NewRunId();

  const CellLoopOptions& options_;
  client::Client& vision_;
  SensorSource& sensor_;
  RobotDriver& robot_;
  CellReport report_;
  bool suction_;
  CellRunSummary summary_;
  bool stopped_ = false;
  double vision_ms_sum_ = 0;
  int refused_scans_in_a_row_ = 0;  // scans whose every grasp the move check refused
  int reconnects_at_last_success_ = 0;  // reconnect attempts made before the last successful one (backoff)
  int empty_in_a_row_ = 0, no_parts_in_a_row_ = 0, failed_in_a_row_ = 0, shakes_in_a_row_ = 0;
  int cut_in_a_row_ = 0;  // scans whose search its time budget cut before it found anything
  const std::string report_id_prefix_;
  int64_t reports_sent_ = 0;
};

std::string CellLoop::NewRunId() {
  std::random_device device;
  std::uniform_int_distribution<uint64_t> bits;
  return absl::StrFormat("%016x%016x", bits(device), bits(device));
}

CellRunSummary CellLoop::Run() {
  const StageClock::time_point t_run = StageClock::now();
  report_.Start(options_.cell, sensor_.Describe(), robot_.Name());
  if (options_.gripper_kind_from_server) LearnGripperKind();
  PrepareRobot();
  while (!stopped_) Scan();
  SummarizeTimings(vision_ms_sum_, MillisecondsSince(t_run), &summary_);
  report_.Summary(summary_);
  return summary_;
}

void CellLoop::Stop(StopReason reason, std::string message) {
  summary_.stop = reason;
  summary_.message = std::move(message);
  stopped_ = true;
}

void CellLoop::StopOnRobotError(const std::string& step, const absl::Status& status) {
  Stop(StopReason::kRobotError, absl::StrCat("robot error during ", step, ": ", status.ToString(),
                                             " -- no further moves; check the cell before restarting"));
}

std::unique_ptr<grpc::ClientContext> CellLoop::CallContext() const {
  std::unique_ptr<grpc::ClientContext> context = vision_.NewContext();
  context->set_deadline(std::chrono::system_clock::now() + options_.rpc_timeout);
  return context;
}

void CellLoop::LearnGripperKind() {
  const absl::StatusOr<GripperKind> kind = LookUpGripperKind(vision_, options_.cell, options_.gripper);
  if (!kind.ok()) return report_.GripperKindUnknown(std::string(kind.status().message()), suction_);
  suction_ = kind->vacuum;
  report_.GripperKindFromServer(kind->gripper, suction_);
}

void CellLoop::PrepareRobot() {
  if (absl::Status s = robot_.Connect(); !s.ok()) return StopOnRobotError("connect", s);
  const absl::Status opened = robot_.Gripper(suction_ ? GripperCommand::kSuctionOff : GripperCommand::kOpen);
  if (!opened.ok()) StopOnRobotError("initial gripper open", opened);
}

// One scan: acquire -> recognise -> (no grasp: maybe shake the bin) or choose -> move -> report for each grasp.
void CellLoop::Scan() {
  if (options_.max_cycles > 0 && summary_.cycles >= options_.max_cycles) {
    return Stop(StopReason::kMaxCycles, absl::StrCat("reached max_cycles = ", options_.max_cycles));
  }
  const StageClock::time_point t_scan = StageClock::now();
  const std::optional<Eigen::Isometry3d> X_WE = GoToScanStation(summary_.cycles + 1);
  if (stopped_) return;
  absl::StatusOr<std::optional<SensorFrame>> frame = sensor_.Next();
  if (!frame.ok()) return Stop(StopReason::kSensorError, "sensor error: " + frame.status().ToString());
  if (!frame->has_value()) return Stop(StopReason::kReplayFinished, "no more recorded images");
  CycleRecord record;
  record.cycle = ++summary_.cycles;
  const std::string label =
      X_WE ? absl::StrCat((*frame)->label, " from station ",
                          (record.cycle - 1) % static_cast<int>(options_.scan_stations.size()) + 1)
           : (*frame)->label;
  const std::optional<v1::PlanPicksResponse> reply = Recognise(std::move(**frame), X_WE, label, record, t_scan);
  if (!reply) return;
  if (options_.on_reply) options_.on_reply(record.cycle, *reply);
  if (reply->grasps_size() == 0) return ScanWithoutGrasp(*reply, label, record, t_scan);
  empty_in_a_row_ = no_parts_in_a_row_ = cut_in_a_row_ = 0;
  PickFromReply(*reply, label, record, t_scan);
}

std::optional<Eigen::Isometry3d> CellLoop::GoToScanStation(int scan) {
  if (options_.scan_stations.empty()) return std::nullopt;
  const size_t station = static_cast<size_t>(scan - 1) % options_.scan_stations.size();
  const Eigen::Isometry3d X_WT = options_.scan_stations[station] * options_.X_ET;
  const std::string step = absl::StrCat("move to scan station ", station + 1);
  if (absl::Status s = CheckMove(X_WT, options_.workspace, "scan station"); !s.ok()) {
    Stop(StopReason::kRobotError, absl::StrCat(step, ": ", s.message(), " -- check the config's scan_stations, X_ET "
                                               "and workspace"));
    return std::nullopt;
  }
  absl::Status moved = robot_.MoveJ(X_WT, options_.approach_speed);
  while (absl::IsUnavailable(moved) && Relink()) moved = robot_.MoveJ(X_WT, options_.approach_speed);
  if (!moved.ok()) {
    StopOnRobotError(step, moved);
    return std::nullopt;
  }
  // The move was confirmed, so the robot stands at the station: the pose it measures now is the pose at capture.
  absl::StatusOr<Eigen::Isometry3d> X_WE = robot_.FlangePoseAtCapture();
  while (absl::IsUnavailable(X_WE.status()) && Relink()) X_WE = robot_.FlangePoseAtCapture();
  if (!X_WE.ok()) {
    StopOnRobotError(absl::StrCat("flange pose at scan station ", station + 1), X_WE.status());
    return std::nullopt;
  }
  return *X_WE;
}

std::optional<v1::PlanPicksResponse> CellLoop::Recognise(SensorFrame&& frame,
                                                         const std::optional<Eigen::Isometry3d>& X_WE,
                                                         const std::string& label, CycleRecord& record,
                                                         StageClock::time_point t_scan) {
  v1::PlanPicksRequest request = PlanPicksRequestFor(options_, std::move(frame));
  if (X_WE) *request.mutable_x_we() = PoseToProto(*X_WE);
  v1::PlanPicksResponse reply;
  const StageClock::time_point t_vision = StageClock::now();
  const grpc::Status rpc = vision_.picks().PlanPicks(CallContext().get(), request, &reply);
  record.vision_ms = MillisecondsSince(t_vision);
  vision_ms_sum_ += record.vision_ms;
  if (rpc.ok()) return reply;
  record.outcome = "vision_error";
  record.total_ms = MillisecondsSince(t_scan);
  summary_.records.push_back(record);
  const int code = static_cast<int>(rpc.error_code());
  report_.VisionFailed(record, label, code, rpc.error_message());
  Stop(StopReason::kVisionError, absl::StrCat("vision call failed (gRPC code ", code, "): ", rpc.error_message(),
                                              " -- robot left where it was"));
  return std::nullopt;
}

void CellLoop::ScanWithoutGrasp(const v1::PlanPicksResponse& reply, const std::string& label, CycleRecord& record,
                                StageClock::time_point t_scan) {
  ++summary_.empty_scans;
  if (reply.budget_exhausted()) return SearchCut(record, label, reply, t_scan);
  cut_in_a_row_ = 0;
  ++empty_in_a_row_;
  const bool no_parts = reply.status() == v1::PICK_STATUS_NO_PARTS;
  no_parts_in_a_row_ = no_parts ? no_parts_in_a_row_ + 1 : 0;
  record.outcome = no_parts                                           ? "no_parts"
                   : reply.status() == v1::PICK_STATUS_POOR_IMAGE ? "poor_image"
                                                                      : "not_pickable";
  record.total_ms = MillisecondsSince(t_scan);
  summary_.records.push_back(record);
  report_.ScanWithoutGrasp(record, label, reply);
  if (empty_in_a_row_ < options_.max_empty_scans) return;
  if (no_parts_in_a_row_ == empty_in_a_row_) {
    return Stop(StopReason::kBeltEmpty,
                absl::StrCat("no parts in ", empty_in_a_row_, " scans in a row: belt/bin empty"));
  }
  const std::string why = absl::StrCat("no grasp in ", empty_in_a_row_, " scans in a row (last: ", record.outcome, ")");
  if (const std::string unknown = UnknownObjectMessage(reply); !unknown.empty()) {
    return Stop(StopReason::kNothingPickable, absl::StrCat(why, "; call for help: ", unknown));
  }
  if (shakes_in_a_row_ >= options_.max_shakes) {
    const std::string after_shakes =
        absl::StrCat(" after ", shakes_in_a_row_, " shakes in a row (max_shakes ", options_.max_shakes, ")");
    return Stop(StopReason::kNothingPickable, options_.max_shakes == 0 ? why : why + after_shakes);
  }
  ShakeBin(record.cycle, why);
}

// The server's search ran out of its time budget before it was done and the reply has no grasp: not an empty bin
// and not a reason to shake; the loop looks again, and stops after max_empty_scans such scans in a row (the deadline is too short).
void CellLoop::SearchCut(CycleRecord& record, const std::string& label, const v1::PlanPicksResponse& reply,
                         StageClock::time_point t_scan) {
  record.outcome = "budget_exhausted";
  record.total_ms = MillisecondsSince(t_scan);
  summary_.records.push_back(record);
  report_.ScanWithoutGrasp(record, label, reply);
  if (++cut_in_a_row_ < options_.max_empty_scans) return;
  Stop(StopReason::kVisionError, absl::StrCat("the search ran out of its time budget (", reply.budget_exhausted_stage(),
                                              ") in ", cut_in_a_row_, " scans in a row: give PlanPicks a later ",
                                              "deadline -- robot left where it was"));
}

// Parts are there but none can be taken: shake the bin so they come to lie differently, and look again.
void CellLoop::ShakeBin(int cycle, const std::string& why) {
  const StageClock::time_point t_shake = StageClock::now();
  const absl::Status shaken = sensor_.Shake();
  if (absl::IsUnimplemented(shaken)) {
    return Stop(StopReason::kNothingPickable,
                absl::StrCat(why, "; max_shakes is ", options_.max_shakes,
                             " but the sensor source cannot shake the bin (", shaken.message(), ")"));
  }
  if (!shaken.ok()) return Stop(StopReason::kSensorError, "bin shake failed: " + shaken.ToString());
  ++summary_.shakes;
  ++shakes_in_a_row_;
  report_.Shake(cycle, why, summary_.shakes, shakes_in_a_row_, options_.max_shakes, sensor_.LastShake(),
                MillisecondsSince(t_shake));
  empty_in_a_row_ = no_parts_in_a_row_ = 0;
}

// The grasps of this reply, one after the other: the first in rank order, then (picks_per_scan > 1) the best one
// on another detection that the reply says stays valid after every pick made from this scan so far. A grasp whose
// motion fails the move check is not attempted (logged) and the next one in rank order is tried instead.
void CellLoop::PickFromReply(const v1::PlanPicksResponse& reply, const std::string& label,
                             const CycleRecord& scan_record, StageClock::time_point t_scan) {
  std::vector<int> picked_detections;
  std::vector<const v1::Grasp*> refused;
  const int picks_wanted = std::max(1, options_.picks_per_scan);
  int pick = 0;
  while (pick < picks_wanted) {
    const v1::Grasp* grasp = NextIndependentGrasp(reply, picked_detections, refused);
    if (grasp == nullptr && pick == 0) return EveryGraspRefused(scan_record.cycle, static_cast<int>(refused.size()));
    if (grasp == nullptr) return report_.NoFurtherGrasp(scan_record.cycle, picked_detections);
    const absl::StatusOr<Eigen::Isometry3d> X_WT = CheckedGraspPose(*grasp);
    if (!X_WT.ok()) {
      RefuseGrasp(reply, *grasp, label, scan_record.cycle, X_WT.status());
      refused.push_back(grasp);
      continue;
    }
    ++pick;
    const StageClock::time_point t_pick = StageClock::now();
    // The first grasp's record is the scan's (with its vision time); later ones time their robot work only.
    CycleRecord record = pick == 1 ? scan_record : CycleRecord();
    record.cycle = scan_record.cycle;
    record.pick_in_scan = pick;
    picked_detections.push_back(grasp->detection_id());
    if (!TakeGrasp(reply, *grasp, *X_WT, label, pick == 1 ? t_scan : t_pick, record)) return;
  }
}

absl::StatusOr<Eigen::Isometry3d> CellLoop::CheckedGraspPose(const v1::Grasp& grasp) const {
  absl::StatusOr<Eigen::Isometry3d> X_WT = IsometryFromProto(grasp.x_wt());
  if (!X_WT.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("move refused: grasp X_WT: ", X_WT.status().message()));
  }
  if (absl::Status s = CheckPickMotion(*X_WT, options_); !s.ok()) return s;
  return X_WT;
}

void CellLoop::RefuseGrasp(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const std::string& label,
                           int cycle, const absl::Status& why) {
  CycleRecord record;
  record.cycle = cycle;
  record.outcome = "not_attempted";
  record.detection_id = grasp.detection_id();
  record.grasp_point = grasp.grasp_point();
  summary_.records.push_back(record);
  ++summary_.refused_grasps;
  report_.GraspRefused(record, label, why);
  if (options_.report_outcomes) SendReport(NotAttemptedReport(options_, reply, grasp, why), record);
}

void CellLoop::EveryGraspRefused(int cycle, int refused) {
  if (++refused_scans_in_a_row_ < options_.max_empty_scans) return;
  Stop(StopReason::kNothingPickable,
       absl::StrCat("no grasp could be sent in ", refused_scans_in_a_row_, " scans in a row (scan ", cycle, ": all ",
                    refused,
                    " grasps refused by the move check): check the config's workspace box and tilt limit and the "
                    "calibration"));
}

bool CellLoop::TakeGrasp(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const Eigen::Isometry3d& X_WT,
                         const std::string& label, StageClock::time_point t_start, CycleRecord& record) {
  record.detection_id = grasp.detection_id();
  record.grasp_point = grasp.grasp_point();
  record.independent_of_detections.assign(grasp.independent_of_detections().begin(),
                                          grasp.independent_of_detections().end());
  record.X_WT = X_WT;
  refused_scans_in_a_row_ = 0;
  const StageClock::time_point t_robot = StageClock::now();
  const PickMotionResult motion =
      RunPickMotion(robot_, record.X_WT, options_, suction_, [this] { return Relink(); });
  const double robot_ms = MillisecondsSince(t_robot);
  record.total_ms = MillisecondsSince(t_start);
  if (!motion.status.ok()) {
    record.outcome = "robot_error";
    summary_.records.push_back(record);
    report_.RobotError(record, label, motion.step, motion.status);
    StopOnRobotError(motion.step, motion.status);
    return false;
  }
  CountOutcome(motion.held_nothing, record);
  summary_.records.push_back(record);
  report_.Grasp(record, label, grasp, reply.grasps_size(), robot_ms);
  if (options_.report_outcomes) SendReport(PickOutcomeReport(options_, reply, grasp, !motion.held_nothing), record);
  if (failed_in_a_row_ >= options_.max_failed_grasps_in_a_row) {
    Stop(StopReason::kTooManyFailedGrasps,
         absl::StrCat(failed_in_a_row_, " grasps in a row held nothing: check the gripper and the calibration"));
    return false;
  }
  return !motion.held_nothing;  // after an empty grasp the scene may have moved: look again before the next one
}

bool CellLoop::Relink() {
  while (summary_.reconnect_attempts < options_.max_reconnects) {
    const int doublings = std::min(summary_.reconnect_attempts - reconnects_at_last_success_, 4);
    const std::chrono::milliseconds backoff = options_.reconnect_backoff * (1 << doublings);
    std::this_thread::sleep_for(backoff);
    ++summary_.reconnect_attempts;
    const absl::Status reopened = robot_.Reconnect();
    report_.Reconnect(summary_.reconnect_attempts, options_.max_reconnects, backoff.count(), reopened);
    if (reopened.ok()) {
      reconnects_at_last_success_ = summary_.reconnect_attempts;
      return true;
    }
    if (!absl::IsUnavailable(reopened)) return false;  // not a lost link: a person must look
  }
  return false;
}

void CellLoop::CountOutcome(bool held_nothing, CycleRecord& record) {
  if (held_nothing) {
    record.outcome = "grasp_failed";
    ++summary_.failed_grasps;
    ++failed_in_a_row_;
  } else {
    record.outcome = "picked";
    ++summary_.picks;
    failed_in_a_row_ = 0;
    shakes_in_a_row_ = 0;
  }
}

void CellLoop::SendReport(const v1::ReportPickOutcomeRequest& report, const CycleRecord& record) {
  // The id makes the report idempotent, so the channel's retry policy may send it again (to another replica when
  // the first died before it answered) without a second row.
  v1::ReportPickOutcomeRequest with_id = report;
  with_id.set_report_id(absl::StrCat(report_id_prefix_, "-", ++reports_sent_));
  v1::ReportPickOutcomeResponse ack;
  const grpc::Status reported = vision_.picks().ReportPickOutcome(CallContext().get(), with_id, &ack);
  if (reported.ok()) return;
  ++summary_.report_errors;
  report_.OutcomeReportFailed(record, static_cast<int>(reported.error_code()), reported.error_message());
}

}  // namespace

CellRunSummary RunCellLoop(const CellLoopOptions& options, client::Client& vision, SensorSource& sensor,
                           RobotDriver& robot, std::ostream& out) {
  return CellLoop(options, vision, sensor, robot, out).Run();
}

}  // namespace binpick::cell
