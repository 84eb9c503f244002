#include "clients/cell/cell_loop.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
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
        suction_(options.suction) {}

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
  // PlanPicks for the acquired frame; nullopt (and the loop stopped) when the call failed.
  std::optional<v1::PlanPicksResponse> Recognise(SensorFrame&& frame, const std::string& label, CycleRecord& record,
                                                 StageClock::time_point t_scan);
  void ScanWithoutGrasp(const v1::PlanPicksResponse& reply, const std::string& label, CycleRecord& record,
                        StageClock::time_point t_scan);
  void ShakeBin(int cycle, const std::string& why);
  void PickFromReply(const v1::PlanPicksResponse& reply, const std::string& label, const CycleRecord& scan_record,
                     StageClock::time_point t_scan);
  // Moves the robot through `grasp`, records and reports it; false when the loop must scan again or stops.
  bool TakeGrasp(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const std::string& label,
                 StageClock::time_point t_start, CycleRecord& record);
  void CountOutcome(bool held_nothing, CycleRecord& record);
  void ReportOutcome(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const CycleRecord& record,
                     bool held);

  const CellLoopOptions& options_;
  client::Client& vision_;
  SensorSource& sensor_;
  RobotDriver& robot_;
  CellReport report_;
  bool suction_;
  CellRunSummary summary_;
  bool stopped_ = false;
  double vision_ms_sum_ = 0;
  int empty_in_a_row_ = 0, no_parts_in_a_row_ = 0, failed_in_a_row_ = 0, shakes_in_a_row_ = 0;
};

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
  absl::StatusOr<std::optional<SensorFrame>> frame = sensor_.Next();
  if (!frame.ok()) return Stop(StopReason::kSensorError, "sensor error: " + frame.status().ToString());
  if (!frame->has_value()) return Stop(StopReason::kReplayFinished, "no more recorded images");
  CycleRecord record;
  record.cycle = ++summary_.cycles;
  const std::string label = (*frame)->label;
  const std::optional<v1::PlanPicksResponse> reply = Recognise(std::move(**frame), label, record, t_scan);
  if (!reply) return;
  if (options_.on_reply) options_.on_reply(record.cycle, *reply);
  if (reply->grasps_size() == 0) return ScanWithoutGrasp(*reply, label, record, t_scan);
  empty_in_a_row_ = no_parts_in_a_row_ = 0;
  PickFromReply(*reply, label, record, t_scan);
}

std::optional<v1::PlanPicksResponse> CellLoop::Recognise(SensorFrame&& frame, const std::string& label,
                                                         CycleRecord& record, StageClock::time_point t_scan) {
  const v1::PlanPicksRequest request = PlanPicksRequestFor(options_, std::move(frame));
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
// on another detection that the reply says stays valid after every pick made from this scan so far.
void CellLoop::PickFromReply(const v1::PlanPicksResponse& reply, const std::string& label,
                             const CycleRecord& scan_record, StageClock::time_point t_scan) {
  std::vector<int> picked_detections;
  const int picks_wanted = std::max(1, options_.picks_per_scan);
  for (int pick = 1; pick <= picks_wanted; ++pick) {
    const v1::Grasp* grasp = NextIndependentGrasp(reply, picked_detections);
    if (grasp == nullptr) return report_.NoFurtherGrasp(scan_record.cycle, picked_detections);
    const StageClock::time_point t_pick = StageClock::now();
    // The first grasp's record is the scan's (with its vision time); later ones time their robot work only.
    CycleRecord record = pick == 1 ? scan_record : CycleRecord();
    record.cycle = scan_record.cycle;
    record.pick_in_scan = pick;
    picked_detections.push_back(grasp->detection_id());
    if (!TakeGrasp(reply, *grasp, label, pick == 1 ? t_scan : t_pick, record)) return;
  }
}

bool CellLoop::TakeGrasp(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const std::string& label,
                         StageClock::time_point t_start, CycleRecord& record) {
  record.detection_id = grasp.detection_id();
  record.grasp_point = grasp.grasp_point();
  record.independent_of_detections.assign(grasp.independent_of_detections().begin(),
                                          grasp.independent_of_detections().end());
  record.X_WT = IsometryFromProto(grasp.x_wt());
  const StageClock::time_point t_robot = StageClock::now();
  const PickMotionResult motion = RunPickMotion(robot_, record.X_WT, options_, suction_);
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
  if (options_.report_outcomes) ReportOutcome(reply, grasp, record, !motion.held_nothing);
  if (failed_in_a_row_ >= options_.max_failed_grasps_in_a_row) {
    Stop(StopReason::kTooManyFailedGrasps,
         absl::StrCat(failed_in_a_row_, " grasps in a row held nothing: check the gripper and the calibration"));
    return false;
  }
  return !motion.held_nothing;  // after an empty grasp the scene may have moved: look again before the next one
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

void CellLoop::ReportOutcome(const v1::PlanPicksResponse& reply, const v1::Grasp& grasp, const CycleRecord& record,
                             bool held) {
  const v1::ReportPickOutcomeRequest report = PickOutcomeReport(options_, reply, grasp, held);
  v1::ReportPickOutcomeResponse ack;
  const grpc::Status reported = vision_.picks().ReportPickOutcome(CallContext().get(), report, &ack);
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
