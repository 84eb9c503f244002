// The cell loop end to end: the real binpickd on a free loopback port with a temporary database (part, cell and
// homography set up as tools/demo.sh does), the synthetic belt as the sensor, and the simulated robot or the
// TCP-line driver against a fake robot.

#include "clients/cell/cell_loop.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "clients/cell/proto_convert.h"
#include "clients/cell/sensor_source.h"
#include "clients/cell/simulated_robot.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cpp/pick_commands.h"
#include "engine/common/file_contents.h"
#include "tests/cell/fake_robots.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"
#include "tests/e2e/tls_test_certs.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;
using binpick::testing::BinpickdProcess;
using binpick::testing::DemoFile;
using binpick::testing::TempDir;

// The simulated robot grasps from and releases onto the belt.
void OnBelt(SimulatedRobot& robot, SyntheticBeltSource* b) {
  robot.SetWorld([b](const Eigen::Isometry3d& X) { return b->TryGrasp(X); },
                 [b](const Eigen::Isometry3d& X) { b->Release(X); });
}

// The belt cell of tools/demo.sh on the server `c` talks to (admin): the demo part and gripper, a cell with its ROI
// and the seed's homography. *token gets the cell's token.
void CreateBeltCell(client::Client& c, std::string* token) {
  v1::CreatePartRequest cp;
  cp.set_part_id("l-joint");
  *cp.mutable_part() = binpick::testing::DemoPart();
  v1::Part part;
  ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), cp, &part).ok());
  v1::CreateGripperRequest cg;
  cg.set_gripper_id("parallel");
  *cg.mutable_gripper() = binpick::testing::DemoGripper();
  v1::Gripper gripper;
  ASSERT_TRUE(c.grippers().CreateGripper(c.NewContext().get(), cg, &gripper).ok());
  v1::CreateCellRequest cc;
  cc.set_cell_id("belt");
  cc.mutable_cell()->set_default_part("parts/l-joint");
  cc.mutable_cell()->set_default_gripper("grippers/parallel");
  cc.mutable_cell()->set_robot_brand(v1::ROBOT_BRAND_MITSUBISHI);
  v1::ImageRect* roi = cc.mutable_cell()->mutable_roi()->mutable_image_rect();
  roi->set_y_px(40);
  roi->set_width_px(640);
  roi->set_height_px(400);
  v1::Cell cell;
  ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
  *token = cell.token();
  auto pairs = client::ReadPixelPairsCsv(DemoFile("seed_table3_pairs.csv"));
  ASSERT_TRUE(pairs.ok()) << pairs.status();
  v1::SolveHomographyRequest sh;
  sh.set_parent("cells/belt");
  sh.set_calibration_id("seed");
  for (const auto& p : *pairs) *sh.add_pairs() = p;
  v1::Calibration calibration;
  ASSERT_TRUE(c.calibrations().SolveHomography(c.NewContext().get(), sh, &calibration).ok());
}

class CellLoopE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    client::Client c = server_.NewClient();
    CreateBeltCell(c, &token_);
  }

  CellLoopOptions Loop() const {
    CellLoopOptions o;
    o.cell = "cells/belt";
    o.X_W_place.translation() = Eigen::Vector3d(0.3, 0.25, 0.05);
    o.X_W_place.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    o.max_cycles = 60;
    return o;
  }

  // Loop() with a workspace box around the place pose only: every grasp on the belt lies outside it.
  CellLoopOptions LoopWithAWorkspaceAroundThePlacePoseOnly() const {
    CellLoopOptions o = Loop();
    o.workspace.min_m = Eigen::Vector3d(0.25, 0.2, 0.0);
    o.workspace.max_m = Eigen::Vector3d(0.35, 0.3, 0.2);
    return o;
  }

  client::Client Vision() const { return server_.NewClient(token_); }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
  std::string token_;
};

TEST_F(CellLoopE2E, EmptiesASyntheticBeltOf20PartsWithTheSimulatedRobot) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 20;
  belt_options.seed = 11;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok()) << belt.status();
  SyntheticBeltSource* b = belt->get();
  SimulatedRobot robot;
  OnBelt(robot, b);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(Loop(), vision, **belt, robot, log);
  std::fprintf(stderr, "%s", log.str().c_str());
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << summary.message;
  EXPECT_EQ(summary.picks, 20);
  EXPECT_EQ(summary.failed_grasps, 0);
  EXPECT_EQ(b->delivered(), 20);
  EXPECT_EQ(b->on_belt(), 0);
  EXPECT_EQ(b->waiting(), 0);
  EXPECT_EQ(summary.empty_scans, 2);  // max_empty_scans confirmations of the empty belt
  // Every grasp: MoveJ to 8 cm above along the approach, MoveL down to X_WT, close there, up, place, open.
  const auto& cmds = robot.commands();
  ASSERT_EQ(cmds.size(), 1u + 20u * 8u);
  for (int i = 0; i < 20; ++i) {
    const RecordedCommand* c = &cmds[1 + 8 * i];
    const Eigen::Isometry3d& X_WT = summary.records[i].X_WT;
    EXPECT_EQ(c[0].kind, RecordedCommand::Kind::kMoveJ);
    EXPECT_NEAR((c[0].X_WT.translation() - X_WT.translation()).norm(), 0.08, 1e-9);
    EXPECT_GT(c[0].X_WT.translation().z(), X_WT.translation().z() + 0.07);  // approach from above
    EXPECT_EQ(c[1].kind, RecordedCommand::Kind::kMoveL);
    EXPECT_TRUE(c[1].X_WT.isApprox(X_WT));
    EXPECT_EQ(c[2].gripper, GripperCommand::kClose);
    EXPECT_NEAR(c[3].X_WT.translation().z() - X_WT.translation().z(), 0.10, 1e-9);
    EXPECT_TRUE(c[5].X_WT.isApprox(Loop().X_W_place));
    EXPECT_EQ(c[6].gripper, GripperCommand::kOpen);
  }
  EXPECT_GT(summary.vision_ms_median, 0.0);
  EXPECT_GE(summary.total_ms_median, summary.vision_ms_median);
}

// Several picks per scan: the bin (belt of 20, 4 in view) is emptied in fewer scans than picks, and every grasp
// after the first of a scan is checked against the reply it came from: on another detection, and listed by the
// server as independent of every detection already picked from that scan. Each executed grasp is reported.
TEST_F(CellLoopE2E, ThreePicksPerScanEmptyTheBeltInFewerScansWithOnlyIndependentGrasps) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 20;
  belt_options.seed = 11;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok()) << belt.status();
  SyntheticBeltSource* b = belt->get();
  SimulatedRobot robot;
  OnBelt(robot, b);
  client::Client vision = Vision();
  CellLoopOptions options = Loop();
  options.picks_per_scan = 3;
  std::map<int, v1::PlanPicksResponse> replies;
  options.on_reply = [&](int scan, const v1::PlanPicksResponse& reply) { replies[scan] = reply; };
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **belt, robot, log);
  std::fprintf(stderr, "%s", log.str().c_str());
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << summary.message;
  EXPECT_EQ(summary.picks, 20);
  EXPECT_EQ(summary.failed_grasps, 0);
  EXPECT_EQ(b->delivered(), 20);
  EXPECT_EQ(b->on_belt(), 0);
  const int scans_with_grasps = summary.cycles - summary.empty_scans;
  EXPECT_LT(scans_with_grasps, summary.picks);
  EXPECT_LE(scans_with_grasps, 10);  // 4 in view: 3 a scan while the feed keeps up
  EXPECT_EQ(static_cast<int>(replies.size()), summary.cycles);
  int third_picks = 0;
  std::map<int, std::vector<int>> picked_in_scan;
  for (const CycleRecord& r : summary.records) {
    if (r.pick_in_scan == 0) continue;
    ASSERT_EQ(r.outcome, "picked");
    ASSERT_TRUE(replies.count(r.cycle));
    const v1::PlanPicksResponse& reply = replies[r.cycle];
    // The grasp as the reply gave it (same pose, same detection).
    const v1::Grasp* from_reply = nullptr;
    for (const v1::Grasp& g : reply.grasps()) {
      const Eigen::Vector3d p(g.x_wt().position_m(0), g.x_wt().position_m(1), g.x_wt().position_m(2));
      if (g.detection_id() == r.detection_id && (p - r.X_WT.translation()).norm() < 1e-9) from_reply = &g;
    }
    ASSERT_NE(from_reply, nullptr) << "cycle " << r.cycle << ": executed grasp not in the reply";
    std::vector<int>& earlier = picked_in_scan[r.cycle];
    EXPECT_EQ(static_cast<int>(earlier.size()) + 1, r.pick_in_scan);
    if (earlier.empty()) {
      EXPECT_EQ(from_reply->rank(), 1) << "the first grasp of a scan is the best one";
    }
    for (int d : earlier) {
      EXPECT_NE(from_reply->detection_id(), d) << "cycle " << r.cycle << ": detection picked twice";
      EXPECT_NE(std::find(from_reply->independent_of_detections().begin(),
                          from_reply->independent_of_detections().end(), d),
                from_reply->independent_of_detections().end())
          << "cycle " << r.cycle << " pick " << r.pick_in_scan << ": grasp not independent of detection " << d;
    }
    earlier.push_back(from_reply->detection_id());
    EXPECT_LE(r.pick_in_scan, 3);
    if (r.pick_in_scan == 3) ++third_picks;
    if (r.pick_in_scan > 1) {
      EXPECT_EQ(r.vision_ms, 0.0);  // no new scan for it
    }
  }
  EXPECT_GE(third_picks, 4);
  // 1 initial open + 8 commands per grasp, as with one pick per scan.
  EXPECT_EQ(robot.commands().size(), 1u + 20u * 8u);
  EXPECT_GT(summary.vision_ms_per_pick, 0.0);
  EXPECT_GT(summary.total_ms_per_pick, summary.vision_ms_per_pick);
  // Every executed grasp was reported.
  client::Client admin = server_.NewClient();
  v1::GetPickStatsRequest stats_request;
  stats_request.set_cell("cells/belt");
  v1::PickStats stats;
  ASSERT_TRUE(admin.picks().GetPickStats(admin.NewContext().get(), stats_request, &stats).ok());
  EXPECT_EQ(stats.attempts(), 20);
  EXPECT_EQ(stats.successes(), 20);
}

// A grasp that holds nothing ends the scan's run of picks: the next grasp comes from a new scan.
TEST_F(CellLoopE2E, AFailedGraspAmongSeveralPicksPerScanMakesTheLoopScanAgain) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 6;
  belt_options.seed = 3;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok()) << belt.status();
  SyntheticBeltSource* b = belt->get();
  SimulatedRobotOptions robot_options;
  robot_options.fail_grasps = {2};
  SimulatedRobot robot(robot_options);
  OnBelt(robot, b);
  client::Client vision = Vision();
  CellLoopOptions options = Loop();
  options.picks_per_scan = 3;
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << log.str();
  EXPECT_EQ(summary.picks, 6);
  EXPECT_EQ(summary.failed_grasps, 1);
  EXPECT_EQ(b->delivered(), 6);
  ASSERT_GE(summary.records.size(), 3u);
  EXPECT_EQ(summary.records[0].pick_in_scan, 1);
  EXPECT_EQ(summary.records[1].outcome, "grasp_failed");
  EXPECT_EQ(summary.records[1].pick_in_scan, 2);
  EXPECT_EQ(summary.records[2].pick_in_scan, 1) << log.str();  // scanned again after the miss
  EXPECT_EQ(summary.records[2].cycle, 2);
  client::Client admin = server_.NewClient();
  v1::GetPickStatsRequest stats_request;
  stats_request.set_cell("cells/belt");
  v1::PickStats stats;
  ASSERT_TRUE(admin.picks().GetPickStats(admin.NewContext().get(), stats_request, &stats).ok());
  EXPECT_EQ(stats.attempts(), 7);
  EXPECT_EQ(stats.successes(), 6);
}

TEST_F(CellLoopE2E, AGraspThatHoldsNothingLeavesThePartForTheNextScan) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 5;
  belt_options.seed = 3;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok()) << belt.status();
  SyntheticBeltSource* b = belt->get();
  SimulatedRobotOptions robot_options;
  robot_options.fail_grasps = {2, 3};
  SimulatedRobot robot(robot_options);
  OnBelt(robot, b);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(Loop(), vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << log.str();
  EXPECT_EQ(summary.picks, 5);
  EXPECT_EQ(summary.failed_grasps, 2);
  EXPECT_EQ(b->delivered(), 5);
  EXPECT_NE(log.str().find("grasp_failed"), std::string::npos);
}

// The bin shake (max_shakes). A part with one grasp point whose grasp held nothing is not offered again at the same
// place (REJECTION_REASON_RECENTLY_FAILED): the scans after the miss show a part but no grasp, as a stuck part in a
// real bin. The part is the demo L with only its first grasp point.
class CellLoopShakeE2E : public CellLoopE2E {
 protected:
  void SetUp() override {
    CellLoopE2E::SetUp();
    client::Client c = server_.NewClient();
    v1::CreatePartRequest cp;
    cp.set_part_id("l-joint-one-grasp");
    *cp.mutable_part() = binpick::testing::DemoPart();
    ASSERT_GE(cp.part().grasp_points_size(), 2);
    cp.mutable_part()->mutable_grasp_points()->DeleteSubrange(1, cp.part().grasp_points_size() - 1);
    v1::Part part;
    ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), cp, &part).ok());
  }

  CellLoopOptions ShakeLoop(int max_shakes) const {
    CellLoopOptions o = Loop();
    o.part = "parts/l-joint-one-grasp";
    o.max_shakes = max_shakes;
    o.max_cycles = 30;
    return o;
  }

  // One part on the belt (each test places it elsewhere: failures are remembered per cell and place).
  static std::unique_ptr<SyntheticBeltSource> OnePartBelt(uint32_t seed) {
    SyntheticBeltOptions belt_options;
    belt_options.total_parts = 1;
    belt_options.seed = seed;
    return std::move(*SyntheticBeltSource::Create(belt_options));
  }
};

// The sensor without a shaker: forwards to a belt but keeps SensorSource's Shake() (Unimplemented).
class NoShakerSource : public SensorSource {
 public:
  explicit NoShakerSource(SensorSource* inner) : inner_(inner) {}
  absl::StatusOr<std::optional<SensorFrame>> Next() override { return inner_->Next(); }
  std::string Describe() const override { return "fixed camera over " + inner_->Describe(); }

 private:
  SensorSource* inner_;
};

TEST_F(CellLoopShakeE2E, ShakesTheBeltWhenItsPartCannotBeGraspedWhereItLiesAndThenPicksIt) {
  std::unique_ptr<SyntheticBeltSource> belt = OnePartBelt(5);
  SyntheticBeltSource* b = belt.get();
  SimulatedRobotOptions robot_options;
  robot_options.fail_grasps = {1};
  SimulatedRobot robot(robot_options);
  OnBelt(robot, b);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(ShakeLoop(2), vision, *belt, robot, log);
  std::fprintf(stderr, "%s", log.str().c_str());
  // Scan 1: the grasp holds nothing; 2, 3: the part is seen but not offered; shake; 4: picked; 5, 6: empty belt.
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << summary.message;
  EXPECT_EQ(summary.shakes, 1);
  EXPECT_EQ(b->shakes(), 1);
  EXPECT_EQ(summary.failed_grasps, 1);
  EXPECT_EQ(summary.picks, 1);
  EXPECT_EQ(b->delivered(), 1);
  EXPECT_EQ(summary.cycles, 6);
  ASSERT_GE(summary.records.size(), 4u);
  EXPECT_EQ(summary.records[1].outcome, "not_pickable");
  EXPECT_EQ(summary.records[2].outcome, "not_pickable");
  EXPECT_EQ(summary.records[3].outcome, "picked");
  EXPECT_GT((summary.records[3].X_WT.translation() - summary.records[0].X_WT.translation()).norm(), 0.01)
      << "the shake moved the part";
  EXPECT_NE(log.str().find("shake 1 (1 in a row, max_shakes 2): belt shaken: 1 parts scattered"), std::string::npos);
  EXPECT_NE(log.str().find(", 1 shakes (picks_per_scan 1)"), std::string::npos) << "the summary line counts shakes";
}

TEST_F(CellLoopShakeE2E, ASourceThatCannotBeShakenStopsTheLoopAndSaysSo) {
  std::unique_ptr<SyntheticBeltSource> belt = OnePartBelt(5);
  SyntheticBeltSource* b = belt.get();
  NoShakerSource camera(belt.get());
  SimulatedRobotOptions robot_options;
  robot_options.fail_grasps = {1};
  SimulatedRobot robot(robot_options);
  OnBelt(robot, b);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(ShakeLoop(3), vision, camera, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kNothingPickable) << log.str();
  EXPECT_EQ(summary.shakes, 0);
  EXPECT_EQ(summary.cycles, 3);
  EXPECT_NE(summary.message.find("no grasp in 2 scans in a row"), std::string::npos) << summary.message;
  EXPECT_NE(summary.message.find("cannot shake the bin (fixed camera over synthetic belt"), std::string::npos)
      << summary.message;
  EXPECT_NE(summary.message.find("cannot be shaken"), std::string::npos) << summary.message;
  EXPECT_EQ(b->on_belt(), 1);
}

TEST_F(CellLoopShakeE2E, StopsAfterMaxShakesInARowAndNeverShakesWithTheDefault) {
  for (int max_shakes : {0, 2}) {
    std::unique_ptr<SyntheticBeltSource> belt = OnePartBelt(max_shakes == 0 ? 6 : 8);
    SyntheticBeltSource* b = belt.get();
    SimulatedRobotOptions robot_options;
    for (int i = 1; i <= 20; ++i) robot_options.fail_grasps.insert(i);  // this gripper never holds anything
    SimulatedRobot robot(robot_options);
    OnBelt(robot, b);
    client::Client vision = Vision();
    CellLoopOptions options = ShakeLoop(max_shakes);
    options.max_failed_grasps_in_a_row = 20;
    std::ostringstream log;
    const CellRunSummary summary = RunCellLoop(options, vision, *belt, robot, log);
    EXPECT_EQ(summary.stop, StopReason::kNothingPickable) << log.str();
    EXPECT_EQ(summary.shakes, max_shakes) << log.str();
    EXPECT_EQ(b->shakes(), max_shakes);
    EXPECT_EQ(summary.picks, 0);
    if (max_shakes == 0) {
      EXPECT_EQ(summary.cycles, 3);  // miss, then 2 scans without a grasp: stopped as before shakes existed
      EXPECT_EQ(summary.message, "no grasp in 2 scans in a row (last: not_pickable)");
    } else {
      // Each shake puts the part somewhere new: a grasp there fails too, then 2 scans without a grasp.
      EXPECT_GE(summary.failed_grasps, 2);
      EXPECT_LE(summary.cycles, 9);
      EXPECT_NE(summary.message.find("after 2 shakes in a row (max_shakes 2)"), std::string::npos) << summary.message;
    }
  }
}

TEST_F(CellLoopE2E, StopsSafelyAndSaysWhyWhenTheRobotConnectionDropsMidCycle) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 3;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok());
  // Frames: 1 initial open, 2 MoveJ pre-grasp, 3 MoveL grasp, 4 close: the robot drops the line at the close.
  testing::FakeLineRobot fake(testing::FakeLineRobot::Behaviour::kDropAt, 4);
  TcpLineDriverOptions o;
  o.port = fake.port();
  o.ack_timeout = std::chrono::milliseconds(1000);
  TcpLineDriver robot(o);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(Loop(), vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kRobotError);
  EXPECT_NE(summary.message.find("gripper close"), std::string::npos) << summary.message;
  EXPECT_NE(summary.message.find("closed the connection"), std::string::npos) << summary.message;
  EXPECT_NE(log.str().find("ROBOT ERROR"), std::string::npos);
  EXPECT_EQ(summary.cycles, 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(fake.frames().size(), 4u);  // no further frame after the drop
  EXPECT_TRUE(IsErrorStop(summary.stop));
}

// The robot link drops 3 times during a 20-part run: after a gripper close was executed (frame 4), before a
// retreat was executed (frame 30) and after a pre-grasp move (frame 60; frames counted as received, resends too).
// The loop re-opens the link with backoff, resends the command that failed and goes on: every part delivered,
// none grasped twice, no empty grasp.
TEST_F(CellLoopE2E, TheRobotLinkDroppedThreeTimesReconnectsAndDeliversEveryPartOnce) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 20;
  belt_options.seed = 11;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok()) << belt.status();
  SyntheticBeltSource* b = belt->get();
  // Frames: 1 initial open, then 8 a pick (2 pre-grasp, 3 grasp, 4 close, 5 retreat, .., 8 open, 9 leave).
  testing::WorldLineRobot fake([b](const Eigen::Isometry3d& X) { return b->TryGrasp(X); },
                               [b](const Eigen::Isometry3d& X) { b->Release(X); }, {4, 60}, {30});
  TcpLineDriverOptions o;
  o.port = fake.port();
  o.ack_timeout = std::chrono::milliseconds(3000);
  TcpLineDriver robot(o);
  CellLoopOptions options = Loop();
  options.max_reconnects = 3;
  options.reconnect_backoff = std::chrono::milliseconds(20);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << log.str();
  EXPECT_EQ(summary.reconnect_attempts, 3) << log.str();
  EXPECT_EQ(fake.connections(), 4);
  EXPECT_EQ(summary.picks, 20) << log.str();
  EXPECT_EQ(summary.failed_grasps, 0);
  EXPECT_EQ(fake.grasps_taken(), 20 + 1);  // the close resent after the first drop found the part already held
  EXPECT_EQ(b->delivered(), 20);
  EXPECT_EQ(b->on_belt(), 0);
  EXPECT_EQ(b->waiting(), 0);
  EXPECT_NE(log.str().find("robot link lost: reconnect 1/3 after 20 ms: connected"), std::string::npos) << log.str();
}

// With max_reconnects used up the next drop stops the loop as before.
TEST_F(CellLoopE2E, ADropAfterTheLastAllowedReconnectStopsTheLoop) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 5;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok());
  SyntheticBeltSource* b = belt->get();
  testing::WorldLineRobot fake([b](const Eigen::Isometry3d& X) { return b->TryGrasp(X); },
                               [b](const Eigen::Isometry3d& X) { b->Release(X); }, {}, {3, 7});
  TcpLineDriverOptions o;
  o.port = fake.port();
  TcpLineDriver robot(o);
  CellLoopOptions options = Loop();
  options.max_reconnects = 1;
  options.reconnect_backoff = std::chrono::milliseconds(10);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kRobotError) << log.str();
  EXPECT_EQ(summary.reconnect_attempts, 1);
  EXPECT_NE(summary.message.find("closed the connection"), std::string::npos) << summary.message;
}

TEST_F(CellLoopE2E, ARobotThatAnswersAnErrorStopsTheLoopBeforeAnyFurtherMove) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 3;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok());
  testing::FakeLineRobot fake(testing::FakeLineRobot::Behaviour::kErrorAt, 3);
  TcpLineDriverOptions o;
  o.port = fake.port();
  TcpLineDriver robot(o);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(Loop(), vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kRobotError);
  EXPECT_NE(summary.message.find("position out of reach"), std::string::npos) << summary.message;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto frames = fake.frames();
  ASSERT_EQ(frames.size(), 3u);
  // The refused frame was the grasp pose of the best grasp, in mm, as the loop computed it.
  const Eigen::Vector3d p = 1e3 * summary.records.back().X_WT.translation();
  EXPECT_NEAR(std::stod(frames[2][0]), p.x(), 0.006);
  EXPECT_NEAR(std::stod(frames[2][1]), p.y(), 0.006);
  EXPECT_NEAR(std::stod(frames[2][2]), p.z(), 0.006);
}

// A workspace box around the place pose only: every grasp the server finds on the belt lies outside it, so none
// is attempted, the fake robot gets no move frame at all (only the initial gripper open), each refusal is logged
// with why, and the loop goes on scanning until max_empty_scans scans in a row gave nothing it could send.
TEST_F(CellLoopE2E, GraspsOutsideTheWorkspaceAreNeverSentAndTheLoopGoesOn) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 3;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok());
  CellLoopOptions options = LoopWithAWorkspaceAroundThePlacePoseOnly();
  int grasps_outside = 0;
  options.on_reply = [&](int, const v1::PlanPicksResponse& reply) {
    for (const v1::Grasp& g : reply.grasps()) {
      const Eigen::Vector3d p(g.x_wt().position_m(0), g.x_wt().position_m(1), g.x_wt().position_m(2));
      grasps_outside += (p.array() < options.workspace.min_m.array()).any() ||
                        (p.array() > options.workspace.max_m.array()).any();
    }
  };
  testing::FakeLineRobot fake;
  TcpLineDriverOptions o;
  o.port = fake.port();
  o.workspace = options.workspace;
  TcpLineDriver robot(o);
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kNothingPickable) << log.str();
  EXPECT_EQ(summary.cycles, options.max_empty_scans) << log.str();
  EXPECT_GT(grasps_outside, 0);
  EXPECT_EQ(summary.refused_grasps, grasps_outside);
  EXPECT_EQ(summary.picks, 0);
  EXPECT_NE(log.str().find("NOT ATTEMPTED: move refused: pre-grasp at ["), std::string::npos) << log.str();
  EXPECT_NE(summary.message.find("refused by the move check"), std::string::npos) << summary.message;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto frames = fake.frames();
  ASSERT_EQ(frames.size(), 1u);  // the initial gripper open, no move
  EXPECT_EQ(frames[0][0], "GRIP");
}

// The same refusals reach the server as NOT_ATTEMPTED with the check's reason: the statistics count them apart
// (no attempt, no failure) and the failed-grasp memory does not avoid those grasps on the next scan of the same
// belt, while one FAILED report of the same grasp does make the server avoid it.
TEST_F(CellLoopE2E, RefusedMovesAreReportedNotAttemptedAndAreNeitherFailuresNorAvoided) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 3;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok());
  CellLoopOptions options = LoopWithAWorkspaceAroundThePlacePoseOnly();
  SimulatedRobot robot;
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **belt, robot, log);
  ASSERT_GT(summary.refused_grasps, 0) << log.str();
  EXPECT_EQ(summary.report_errors, 0) << log.str();
  v1::GetPickStatsRequest stats_request;
  stats_request.set_cell("cells/belt");
  v1::PickStats stats;
  ASSERT_TRUE(vision.picks().GetPickStats(vision.NewContext().get(), stats_request, &stats).ok());
  EXPECT_EQ(stats.not_attempted(), summary.refused_grasps);
  EXPECT_EQ(stats.attempts(), 0);
  EXPECT_EQ(stats.successes(), 0);
  // The first scan of the same belt again: every grasp is still offered, none avoided as recently failed.
  auto again = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(again.ok());
  const v1::PlanPicksRequest request = PlanPicksRequestFor(options, std::move(*(*again)->Next().value()));
  const auto plan = [&]() {
    v1::PlanPicksResponse reply;
    EXPECT_TRUE(vision.picks().PlanPicks(vision.NewContext().get(), request, &reply).ok());
    int recently_failed = 0;
    for (const v1::Rejection& r : reply.rejections()) {
      recently_failed += r.reason() == v1::REJECTION_REASON_RECENTLY_FAILED ? 1 : 0;
    }
    return std::make_pair(reply, recently_failed);
  };
  const auto [reply, avoided] = plan();
  ASSERT_GT(reply.grasps_size(), 0);
  EXPECT_EQ(avoided, 0);
  // One executed failure of the best grasp: that one is avoided now.
  v1::ReportPickOutcomeResponse ack;
  ASSERT_TRUE(vision.picks()
                  .ReportPickOutcome(vision.NewContext().get(), PickOutcomeReport(options, reply, reply.grasps(0), false),
                                     &ack)
                  .ok());
  EXPECT_GT(plan().second, 0);
  // A NOT_ATTEMPTED report needs its reason and must not claim success; its pose may be the bad one it was refused for.
  v1::ReportPickOutcomeRequest bad = NotAttemptedReport(options, reply, reply.grasps(0), absl::InvalidArgumentError(""));
  bad.set_reason("");
  EXPECT_EQ(vision.picks().ReportPickOutcome(vision.NewContext().get(), bad, &ack).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::ReportPickOutcomeRequest claimed = NotAttemptedReport(options, reply, reply.grasps(0), absl::InvalidArgumentError("x"));
  claimed.set_success(true);
  EXPECT_EQ(vision.picks().ReportPickOutcome(vision.NewContext().get(), claimed, &ack).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::ReportPickOutcomeRequest nan_pose =
      NotAttemptedReport(options, reply, reply.grasps(0), absl::InvalidArgumentError("move refused: X_WT is NaN"));
  nan_pose.mutable_x_wt()->set_position_m(0, std::nan(""));
  const grpc::Status kept = vision.picks().ReportPickOutcome(vision.NewContext().get(), nan_pose, &ack);
  EXPECT_TRUE(kept.ok()) << kept.error_message();
  ASSERT_TRUE(vision.picks().GetPickStats(vision.NewContext().get(), stats_request, &stats).ok());
  EXPECT_EQ(stats.not_attempted(), summary.refused_grasps + 1);
  EXPECT_EQ(stats.attempts(), 1);
}

TEST_F(CellLoopE2E, AVisionServerThatIsGoneStopsTheLoopWithoutMovingTheRobot) {
  SyntheticBeltOptions belt_options;
  belt_options.total_parts = 2;
  auto belt = SyntheticBeltSource::Create(belt_options);
  ASSERT_TRUE(belt.ok());
  SimulatedRobot robot;
  client::Client vision = Vision();
  server_.Stop();
  CellLoopOptions options = Loop();
  options.rpc_timeout = std::chrono::milliseconds(1500);
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **belt, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kVisionError) << log.str();
  EXPECT_NE(summary.message.find("vision call failed"), std::string::npos);
  EXPECT_EQ(robot.commands().size(), 1u);  // only the initial gripper open
}

TEST_F(CellLoopE2E, TheBinpickCellBinaryRunsFromAJsonConfig) {
  const std::string config = dir_.file("cell.json");
  {
    std::ofstream out(config);
    out << "{\"server\":\"" << server_.address() << "\",\"token\":\"" << token_ << "\",\"cell\":\"cells/belt\","
        << "\"part\":\"parts/l-joint\",\"gripper\":\"grippers/parallel\","
        << "\"place_X_WT\":{\"position_m\":[0.3,0.25,0.05],\"quaternion_wxyz\":[0,1,0,0]},"
        << "\"sensor\":{\"kind\":\"synthetic_belt\",\"shape\":\"l_pipe_joint\",\"parts\":6,\"lamps\":1,"
        << "\"time\":\"night\",\"seed\":5},\"robot\":{\"kind\":\"simulated\"},\"max_cycles\":40,"
        << "\"picks_per_scan\":3}";
  }
  const std::string out_file = dir_.file("cell.out");
  const int rc = std::system((std::string(BINPICK_CELL_PATH) + " --config " + config + " > " + out_file + " 2>&1").c_str());
  const std::string output = ReadFileContents(out_file).value_or("(no output file)");
  EXPECT_EQ(WEXITSTATUS(rc), 0) << output;
  EXPECT_NE(output.find("stopped: belt_empty"), std::string::npos) << output;
  EXPECT_NE(output.find("6 picks"), std::string::npos) << output;
  EXPECT_NE(output.find("6 delivered"), std::string::npos) << output;
  // A bad config is refused with the field named.
  {
    std::ofstream out(config);
    out << "{\"cell\":\"belt\"}";
  }
  const int bad = std::system((std::string(BINPICK_CELL_PATH) + " --config " + config + " > " + out_file + " 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(bad), 2);
  const std::string bad_output = ReadFileContents(out_file).value_or("(no output file)");
  EXPECT_NE(bad_output.find("config: cell: must be \"cells/{cell}\""), std::string::npos) << bad_output;
}

// binpick-cell against the TLS server at `address` with its config's TLS keys `tls_keys` (a JSON fragment ending in
// a comma, or empty for plaintext): exit code and output. The belt of 3 parts, the simulated robot.
std::pair<int, std::string> RunCellBinary(const TempDir& dir, const std::string& address, const std::string& token,
                                          const std::string& tls_keys) {
  const std::string config = dir.file("cell.json");
  std::ofstream(config) << "{\"server\":\"" << address << "\",\"token\":\"" << token << "\"," << tls_keys
                        << "\"cell\":\"cells/belt\",\"rpc_timeout_s\":3,"
                        << "\"place_X_WT\":{\"position_m\":[0.3,0.25,0.05],\"quaternion_wxyz\":[0,1,0,0]},"
                        << "\"sensor\":{\"kind\":\"synthetic_belt\",\"parts\":3,\"seed\":5},"
                        << "\"robot\":{\"kind\":\"simulated\"},\"max_cycles\":20}";
  const std::string out = dir.file("cell.out");
  const int rc = std::system((std::string(BINPICK_CELL_PATH) + " --config " + config + " > " + out + " 2>&1").c_str());
  return std::make_pair(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ReadFileContents(out).value_or(""));
}

// binpick-cell over TLS: the real binpickd serving TLS with certificates made at test time, the config's tls and
// ca_cert; the same config without TLS cannot talk to it (the loop stops on the vision call, the robot unmoved).
TEST(CellLoopTlsE2E, TheBinpickCellBinaryPicksOverTlsAndNotInClear) {
  TempDir dir;
  const binpick::testing::TestCertificates certs = binpick::testing::MakeTestCertificates(dir.path());
  ASSERT_TRUE(certs.ok) << ReadFileContents(dir.file("openssl.log")).value_or("");
  BinpickdProcess server(dir.file("db"), {"--tls-cert", certs.server_cert_path, "--tls-key", certs.server_key_path});
  ASSERT_TRUE(server.ok()) << server.log();
  client::ClientOptions admin;
  admin.address = server.address();
  admin.token = binpick::testing::kAdminToken;
  admin.tls = true;
  admin.ca_cert_pem = certs.ca_pem;
  client::Client c(admin);
  std::string token;
  CreateBeltCell(c, &token);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  const auto [tls_rc, tls_output] =
      RunCellBinary(dir, server.address(), token, "\"tls\":true,\"ca_cert\":\"" + certs.ca_pem_path + "\",");
  EXPECT_EQ(tls_rc, 0) << tls_output;
  EXPECT_NE(tls_output.find("3 picks"), std::string::npos) << tls_output;
  const auto [plain_rc, plain_output] = RunCellBinary(dir, server.address(), token, "");
  EXPECT_EQ(plain_rc, 1) << plain_output;
  EXPECT_NE(plain_output.find("stopped: vision_error"), std::string::npos) << plain_output;
}

// binpick-cell over mutual TLS: binpickd with --tls-client-ca; the config's client_cert + client_key (signed by that
// CA) get the loop through, the same config without them (or with a certificate of another CA) stops on the
// vision call.
TEST(CellLoopTlsE2E, TheBinpickCellBinaryPicksOverMutualTlsWithTheClientCasCertificateOnly) {
  TempDir dir;
  const binpick::testing::TestCertificates certs = binpick::testing::MakeTestCertificates(dir.path());
  ASSERT_TRUE(certs.ok) << ReadFileContents(dir.file("openssl.log")).value_or("");
  BinpickdProcess server(dir.file("db"), {"--tls-cert", certs.server_cert_path, "--tls-key", certs.server_key_path,
                                          "--tls-client-ca", certs.ca_pem_path});
  ASSERT_TRUE(server.ok()) << server.log();
  client::ClientOptions admin;
  admin.address = server.address();
  admin.token = binpick::testing::kAdminToken;
  admin.tls = true;
  admin.ca_cert_pem = certs.ca_pem;
  admin.client_cert_pem = certs.client_cert_pem;
  admin.client_key_pem = certs.client_key_pem;
  client::Client c(admin);
  std::string token;
  CreateBeltCell(c, &token);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  const std::string tls = "\"tls\":true,\"ca_cert\":\"" + certs.ca_pem_path + "\",";
  const auto [mtls_rc, mtls_output] = RunCellBinary(dir, server.address(), token,
                                                    tls + "\"client_cert\":\"" + certs.client_cert_path +
                                                        "\",\"client_key\":\"" + certs.client_key_path + "\",");
  EXPECT_EQ(mtls_rc, 0) << mtls_output;
  EXPECT_NE(mtls_output.find("3 picks"), std::string::npos) << mtls_output;
  const auto [no_cert_rc, no_cert_output] = RunCellBinary(dir, server.address(), token, tls);
  EXPECT_EQ(no_cert_rc, 1) << no_cert_output;
  EXPECT_NE(no_cert_output.find("stopped: vision_error"), std::string::npos) << no_cert_output;
  const auto [other_rc, other_output] =
      RunCellBinary(dir, server.address(), token,
                    tls + "\"client_cert\":\"" + certs.other_client_cert_path + "\",\"client_key\":\"" +
                        certs.other_client_key_path + "\",");
  EXPECT_EQ(other_rc, 1) << other_output;
  EXPECT_NE(other_output.find("stopped: vision_error"), std::string::npos) << other_output;
}

}  // namespace
}  // namespace binpick::cell
