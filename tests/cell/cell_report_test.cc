// The cell loop's report: the exact texts README quotes (rejections by reason, TCP pose, grasp and summary lines)
// and the timing figures of the summary.

#include "clients/cell/cell_report.h"

#include <sstream>
#include <tuple>

#include <gtest/gtest.h>

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;

CycleRecord Executed(const std::string& outcome, double vision_ms, double total_ms) {
  CycleRecord r;
  r.outcome = outcome;
  r.vision_ms = vision_ms;
  r.total_ms = total_ms;
  return r;
}

TEST(CellReport, RejectionsAreCountedByReasonMostFrequentFirst) {
  v1::PlanPicksResponse reply;
  for (v1::RejectionReason reason : {v1::REJECTION_REASON_CLOUD_COLLISION, v1::REJECTION_REASON_TILT,
                                     v1::REJECTION_REASON_TILT, v1::REJECTION_REASON_BIN_COLLISION,
                                     v1::REJECTION_REASON_TILT}) {
    reply.add_rejections()->set_reason(reason);
  }
  EXPECT_EQ(RejectionCounts(reply), "tilt 3, bin_collision 1, cloud_collision 1");
  EXPECT_EQ(RejectionCounts(v1::PlanPicksResponse()), "");
}

TEST(CellReport, PoseTextGivesMillimetresAndTheTcpXAxisHeading) {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.translation() = Eigen::Vector3d(0.4123, -0.018, 0.0355);
  X_WT.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_EQ(PoseText(X_WT), "[412.3, -18.0, 35.5] mm, TCP +X at 90.0 deg");
}

TEST(CellReport, TimingFiguresCoverExecutedGraspsOnlyWithTheMiddleTwoAveraged) {
  CellRunSummary summary;
  summary.picks = 3;
  summary.records = {Executed("picked", 10, 20), Executed("no_parts", 500, 500), Executed("grasp_failed", 30, 50),
                     Executed("picked", 20, 30), Executed("picked", 40, 60)};
  SummarizeTimings(/*vision_ms_sum=*/600, /*run_ms=*/900, &summary);
  EXPECT_DOUBLE_EQ(summary.vision_ms_median, 25);  // of 10, 20, 30, 40
  EXPECT_DOUBLE_EQ(summary.vision_ms_mean, 25);
  EXPECT_DOUBLE_EQ(summary.total_ms_median, 40);   // of 20, 30, 50, 60
  EXPECT_DOUBLE_EQ(summary.total_ms_mean, 40);
  EXPECT_DOUBLE_EQ(summary.run_ms, 900);
  EXPECT_DOUBLE_EQ(summary.vision_ms_per_pick, 200);
  EXPECT_DOUBLE_EQ(summary.total_ms_per_pick, 300);
}

TEST(CellReport, WithoutPicksThePerPickFiguresStayZero) {
  CellRunSummary summary;
  summary.records = {Executed("grasp_failed", 10, 20)};
  SummarizeTimings(10, 100, &summary);
  EXPECT_DOUBLE_EQ(summary.vision_ms_median, 10);
  EXPECT_EQ(summary.vision_ms_per_pick, 0);
  EXPECT_EQ(summary.total_ms_per_pick, 0);
}

TEST(CellReport, GraspLineSaysWhichPickOfTheScanWhenSeveralAreAllowed) {
  v1::Grasp grasp;
  grasp.set_grasp_point("arm_x_end");
  grasp.set_detection_id(2);
  grasp.set_score(1.5234);
  grasp.set_rank(1);
  CycleRecord record = Executed("picked", 12.34, 56.78);
  record.cycle = 4;
  record.pick_in_scan = 2;
  std::ostringstream several, one;
  CellReport(several, 3).Grasp(record, "bin scan #4", grasp, 5, 7.01);
  EXPECT_EQ(several.str(),
            "cycle 4 pick 2/3: bin scan #4: picked arm_x_end (detection 2, score 1.523, rank 1 of 5 grasps) at [0.0, "
            "0.0, 0.0] mm, TCP +X at 0.0 deg; vision 12.3 ms, robot 7.0 ms, total 56.8 ms\n");
  CellReport(one, 1).Grasp(record, "bin scan #4", grasp, 5, 7.01);
  EXPECT_EQ(one.str().rfind("cycle 4: bin scan #4: picked", 0), 0u) << one.str();
}

TEST(CellReport, SummaryLineCountsEverythingAndMentionsFailedReports) {
  CellRunSummary summary;
  summary.stop = StopReason::kBeltEmpty;
  summary.message = "no parts in 2 scans in a row: belt/bin empty";
  std::tie(summary.cycles, summary.picks, summary.failed_grasps) = std::make_tuple(9, 6, 1);
  std::tie(summary.empty_scans, summary.shakes, summary.report_errors) = std::make_tuple(2, 1, 2);
  summary.run_ms = 1234.4;
  std::ostringstream out;
  CellReport(out, 0).Summary(summary);
  EXPECT_EQ(out.str(),
            "summary: stopped: belt_empty (no parts in 2 scans in a row: belt/bin empty); 9 scans, 6 picks, 1 failed "
            "grasps, 2 scans without a grasp, 1 shakes (picks_per_scan 1); per executed grasp: vision median 0.0 ms "
            "(mean 0.0), total median 0.0 ms (mean 0.0); per pick over the run: vision 0.0 ms, total 0.0 ms (run "
            "1234 ms); 2 outcome reports failed\n");
}

}  // namespace
}  // namespace binpick::cell
