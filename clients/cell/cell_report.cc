#include "clients/cell/cell_report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "engine/geometry/angles.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;

// The middle sample, or the mean of the two middle ones for an even count (not Percentile's nearest rank: the
// summary has always printed this median); 0 for none.
double Median(std::vector<double> samples) {
  if (samples.empty()) return 0;
  std::sort(samples.begin(), samples.end());
  const size_t n = samples.size();
  return n % 2 == 1 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
}

double Mean(const std::vector<double>& samples) {
  return std::accumulate(samples.begin(), samples.end(), 0.0) / samples.size();
}

}  // namespace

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

std::string PoseText(const Eigen::Isometry3d& X_WT) {
  const Eigen::Vector3d p_WT_mm = 1e3 * X_WT.translation();
  const Eigen::Vector3d x_T_W = X_WT.linear().col(0);
  return absl::StrFormat("[%.1f, %.1f, %.1f] mm, TCP +X at %.1f deg", p_WT_mm.x(), p_WT_mm.y(), p_WT_mm.z(),
                         std::atan2(x_T_W.y(), x_T_W.x()) * 180.0 / kPi);
}

void SummarizeTimings(double vision_ms_sum, double run_ms, CellRunSummary* summary) {
  std::vector<double> vision_ms, total_ms;
  for (const CycleRecord& r : summary->records) {
    if (r.outcome != "picked" && r.outcome != "grasp_failed") continue;
    vision_ms.push_back(r.vision_ms);
    total_ms.push_back(r.total_ms);
  }
  if (!vision_ms.empty()) {
    summary->vision_ms_median = Median(vision_ms);
    summary->total_ms_median = Median(total_ms);
    summary->vision_ms_mean = Mean(vision_ms);
    summary->total_ms_mean = Mean(total_ms);
  }
  summary->run_ms = run_ms;
  if (summary->picks > 0) {
    summary->vision_ms_per_pick = vision_ms_sum / summary->picks;
    summary->total_ms_per_pick = summary->run_ms / summary->picks;
  }
}

CellReport::CellReport(std::ostream& out, int picks_per_scan) : out_(out), picks_wanted_(std::max(1, picks_per_scan)) {}

std::string CellReport::PickText(const CycleRecord& record) const {
  return picks_wanted_ > 1 ? absl::StrFormat(" pick %d/%d", record.pick_in_scan, picks_wanted_) : "";
}

void CellReport::Start(const std::string& cell, const std::string& sensor, const std::string& robot) {
  out_ << "binpick-cell: " << cell << ", sensor " << sensor << ", robot " << robot << "\n";
}

void CellReport::GripperKindFromServer(const std::string& gripper, bool suction) {
  out_ << "binpick-cell: gripper " << gripper << " is "
       << (suction ? "vacuum (suction on/off)" : "parallel (close/open)") << "\n";
}

void CellReport::GripperKindUnknown(const std::string& why, bool suction) {
  out_ << "binpick-cell: could not read the gripper's kind (" << why << "); using "
       << (suction ? "suction on/off" : "close/open") << "\n";
}

void CellReport::VisionFailed(const CycleRecord& record, const std::string& frame_label, int code,
                              const std::string& message) {
  out_ << absl::StrFormat("cycle %d: %s: PlanPicks failed: code %d %s (vision %.1f ms)\n", record.cycle, frame_label,
                          code, message, record.vision_ms);
}

void CellReport::ScanWithoutGrasp(const CycleRecord& record, const std::string& frame_label,
                                  const v1::PlanPicksResponse& reply) {
  const std::string why = RejectionCounts(reply);
  out_ << absl::StrFormat("cycle %d: %s: %s (%d detections, %d rejected%s); vision %.1f ms, total %.1f ms\n",
                          record.cycle, frame_label, record.outcome, reply.detections_size(), reply.rejections_size(),
                          why.empty() ? "" : ": " + why, record.vision_ms, record.total_ms);
}

void CellReport::Shake(int cycle, const std::string& why, int shakes, int shakes_in_a_row, int max_shakes,
                       const std::string& what, double shake_ms) {
  out_ << absl::StrFormat("cycle %d: %s; shake %d (%d in a row, max_shakes %d): %s in %.1f ms\n", cycle, why, shakes,
                          shakes_in_a_row, max_shakes, what, shake_ms);
}

void CellReport::NoFurtherGrasp(int cycle, const std::vector<int>& picked_detections) {
  out_ << absl::StrFormat("cycle %d: no further grasp independent of detection(s) %s: scanning again\n", cycle,
                          absl::StrJoin(picked_detections, ", "));
}

void CellReport::RobotError(const CycleRecord& record, const std::string& frame_label, const std::string& step,
                            const absl::Status& status) {
  out_ << absl::StrFormat("cycle %d%s: %s: grasp %s at %s; ROBOT ERROR during %s: %s\n", record.cycle,
                          PickText(record), frame_label, record.grasp_point, PoseText(record.X_WT), step,
                          status.ToString());
}

void CellReport::Grasp(const CycleRecord& record, const std::string& frame_label, const v1::Grasp& grasp,
                       int grasps_in_reply, double robot_ms) {
  out_ << absl::StrFormat(
      "cycle %d%s: %s: %s %s (detection %d, score %.3f, rank %d of %d grasps) at %s; vision %.1f ms, robot %.1f ms, "
      "total %.1f ms\n",
      record.cycle, PickText(record), frame_label, record.outcome, grasp.grasp_point(), grasp.detection_id(),
      grasp.score(), grasp.rank(), grasps_in_reply, PoseText(record.X_WT), record.vision_ms, robot_ms,
      record.total_ms);
}

void CellReport::OutcomeReportFailed(const CycleRecord& record, int code, const std::string& message) {
  out_ << absl::StrFormat("cycle %d%s: ReportPickOutcome failed: code %d %s (the loop goes on)\n", record.cycle,
                          PickText(record), code, message);
}

void CellReport::Summary(const CellRunSummary& summary) {
  out_ << absl::StrFormat(
      "summary: stopped: %s (%s); %d scans, %d picks, %d failed grasps, %d scans without a grasp, %d shakes "
      "(picks_per_scan %d); per executed grasp: vision median %.1f ms (mean %.1f), total median %.1f ms (mean "
      "%.1f); per pick over the run: vision %.1f ms, total %.1f ms (run %.0f ms)%s\n",
      StopReasonName(summary.stop), summary.message, summary.cycles, summary.picks, summary.failed_grasps,
      summary.empty_scans, summary.shakes, picks_wanted_, summary.vision_ms_median, summary.vision_ms_mean,
      summary.total_ms_median, summary.total_ms_mean, summary.vision_ms_per_pick, summary.total_ms_per_pick,
      summary.run_ms,
      summary.report_errors > 0 ? absl::StrCat("; ", summary.report_errors, " outcome reports failed") : "")
       << (summary.refused_grasps > 0
               ? absl::StrCat("summary: ", summary.refused_grasps, " grasps not attempted (move check refused)\n")
               : "");
}

void CellReport::Reconnect(int attempt, int max, int64_t backoff_ms, const absl::Status& result) {
  out_ << absl::StrFormat("robot link lost: reconnect %d/%d after %d ms: %s\n", attempt, max, backoff_ms,
                          result.ok() ? "connected, resending the command that failed" : result.ToString());
}

void CellReport::GraspRefused(const CycleRecord& record, const std::string& frame_label, const absl::Status& why) {
  out_ << absl::StrFormat("cycle %d: %s: grasp %s of detection %d NOT ATTEMPTED: %s -- nothing sent, the loop goes "
                          "on\n",
                          record.cycle, frame_label, record.grasp_point, record.detection_id, why.message());
}

}  // namespace binpick::cell
