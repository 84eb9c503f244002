#pragma once
// The cell loop's report (seed 000's "report" step for the operator): one log line per scan without a grasp, per
// executed grasp, per shake and per error, and the summary line with its timing figures. README.md quotes these
// lines and the cell tests check some: change the texts only together with them. Writes to the caller's stream;
// not thread-safe.

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "binpick/v1/picks.pb.h"
#include "clients/cell/cell_run_summary.h"

namespace binpick::cell {

// "tilt 30, cloud_collision 12": the reply's rejections counted by reason, most frequent first.
std::string RejectionCounts(const binpick::v1::PlanPicksResponse& reply);

// "[412.3, -18.0, 35.5] mm, TCP +X at 12.5 deg": a TCP pose in W as the log lines print it.
std::string PoseText(const Eigen::Isometry3d& X_WT);

// Fills the summary's medians and means over the executed grasps (picked or grasp_failed) and the figures per
// successful pick: `vision_ms_sum` (all PlanPicks time) / picks and `run_ms` (the run's wall time) / picks.
void SummarizeTimings(double vision_ms_sum, double run_ms, CellRunSummary* summary);

class CellReport {
 public:
  // `picks_per_scan` as configured: the grasp lines say "pick i/n" when it is above 1.
  CellReport(std::ostream& out, int picks_per_scan);

  // "binpick-cell: cells/c, sensor ..., robot ...".
  void Start(const std::string& cell, const std::string& sensor, const std::string& robot);
  // The gripper's kind as the server gave it, or why it could not be read and what the loop uses instead.
  void GripperKindFromServer(const std::string& gripper, bool suction);
  void GripperKindUnknown(const std::string& why, bool suction);
  // PlanPicks failed for the scan `record` (gRPC `code` and `message`).
  void VisionFailed(const CycleRecord& record, const std::string& frame_label, int code, const std::string& message);
  // A scan whose reply had no grasp: its outcome, detections and rejections by reason.
  void ScanWithoutGrasp(const CycleRecord& record, const std::string& frame_label,
                        const binpick::v1::PlanPicksResponse& reply);
  // The bin was shaken after scan `cycle` (`why`: the scans without a grasp); `what` as the source says it.
  void Shake(int cycle, const std::string& why, int shakes, int shakes_in_a_row, int max_shakes,
             const std::string& what, double shake_ms);
  // No grasp of this scan's reply is independent of the detections picked from it: the loop scans again.
  void NoFurtherGrasp(int cycle, const std::vector<int>& picked_detections);
  // The robot command `step` failed during the grasp of `record`.
  void RobotError(const CycleRecord& record, const std::string& frame_label, const std::string& step,
                  const absl::Status& status);
  // The grasp of `record` was not attempted: its motion failed the move check (`why`); nothing was sent.
  void GraspRefused(const CycleRecord& record, const std::string& frame_label, const absl::Status& why);
  // Reconnect attempt `attempt` of at most `max` after a dropped robot link, made after `backoff_ms`.
  void Reconnect(int attempt, int max, int64_t backoff_ms, const absl::Status& result);
  // An executed grasp (`record.outcome` picked or grasp_failed) of a reply with `grasps_in_reply` grasps.
  void Grasp(const CycleRecord& record, const std::string& frame_label, const binpick::v1::Grasp& grasp,
             int grasps_in_reply, double robot_ms);
  // ReportPickOutcome for the grasp of `record` failed (the loop goes on).
  void OutcomeReportFailed(const CycleRecord& record, int code, const std::string& message);
  // The summary line: why the loop stopped, the counts and the timing figures.
  void Summary(const CellRunSummary& summary);

 private:
  // " pick i/n" for several picks per scan, else "".
  std::string PickText(const CycleRecord& record) const;

  std::ostream& out_;
  int picks_wanted_;
};

}  // namespace binpick::cell
