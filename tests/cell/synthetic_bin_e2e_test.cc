// The simulated 3D bin cell: the synthetic bin sensor source (seeded drop, 16-bit depth + intrinsics, the picked
// instance removed and the scene re-rendered), the simulated robot whose grasp only holds when the TCP is in or at a
// ground-truth part, and the cell loop emptying a bin through the real binpickd (loopback, temporary SQLite
// database; part, gripper, bin cell and sensor-to-world calibration set up as tools/demo.sh does for demo-bin).
// Also the replay of a folder of depth PNGs.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "clients/cell/cell_loop.h"
#include "clients/cell/proto_convert.h"
#include "clients/cell/sensor_source.h"
#include "clients/cell/simulated_robot.h"
#include "clients/cell/simulated_world_report.h"
#include "clients/cell/synthetic_bin_source.h"
#include "clients/cpp/resource_files.h"
#include "engine/common/file_contents.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/pile_settling.h"
#include "tests/cell/bin_cell_fixture.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;
using binpick::testing::BinpickdProcess;
using binpick::testing::DemoFile;
using binpick::testing::TempDir;

SyntheticBinOptions BinOptions(int parts, uint32_t seed) { return binpick::testing::DemoBinOptions(parts, seed); }

// The TCP pose of a grasp point of the demo part on a ground-truth instance: X_WT = X_WO * X_OG * X_GT, with the
// demo gripper's X_GT (10 mm into the part along +Z_G).
Eigen::Isometry3d TruthTcp(const Eigen::Isometry3d& X_WO, const v1::Part& part, int grasp_point) {
  const Eigen::Isometry3d X_OG = IsometryFromProto(part.grasp_points(grasp_point).x_og()).value();
  return X_WO * X_OG * Eigen::Translation3d(0, 0, 0.01);
}

TEST(SyntheticBinSource, FirstScanIsTheDropRenderAndAGraspOnlyHoldsAtARealPart) {
  SyntheticBinOptions options = BinOptions(8, 7);
  options.resettle = false;  // the drop as it is, not settled
  auto source = SyntheticBinSource::Create(options);
  ASSERT_TRUE(source.ok()) << source.status();
  SyntheticBinSource& bin = **source;
  ASSERT_EQ(bin.dropped(), 8);
  auto frame = bin.Next();
  ASSERT_TRUE(frame.ok() && frame->has_value());
  EXPECT_TRUE((*frame)->depth);
  EXPECT_EQ((*frame)->data, *EncodeDepthPng16(bin.scene().depth_m, 1e-4));  // = binpick-synth bin --seed 7
  EXPECT_EQ((*frame)->fx_px, bin.scene().camera.fx_px);
  EXPECT_DOUBLE_EQ((*frame)->depth_scale_m, 1e-4);
  const v1::Part part = binpick::testing::DemoPart();
  ASSERT_GE(part.grasp_points_size(), 1);
  // Nowhere near a part (above the bin): nothing held, nothing removed.
  Eigen::Isometry3d X_far = Eigen::Isometry3d::Identity();
  X_far.translation() = Eigen::Vector3d(0, 0, 0.5);
  EXPECT_FALSE(bin.TryGrasp(X_far));
  EXPECT_EQ(bin.in_bin(), 8);
  ASSERT_EQ(bin.grasps().size(), 1u);
  EXPECT_GT(bin.grasps()[0].distance_m, 0.2);
  // The most visible instance k, at its first grasp point: the TCP lies inside the part, which is taken out.
  int k = 0;
  for (int i = 0; i < bin.dropped(); ++i) {
    if (bin.scene().instances[i].visible_pixels > bin.scene().instances[k].visible_pixels) k = i;
  }
  const Eigen::Isometry3d X_WO_k = bin.scene().instances[k].X_WO;
  EXPECT_TRUE(bin.TryGrasp(TruthTcp(X_WO_k, part, 0)));
  EXPECT_EQ(bin.grasps().back().nearest_instance, k);
  EXPECT_EQ(bin.grasps().back().distance_m, 0.0);
  EXPECT_TRUE(bin.removed()[k]);
  EXPECT_EQ(bin.in_bin(), 7);
  bin.Release(Eigen::Isometry3d::Identity());
  EXPECT_EQ(bin.delivered(), 1);
  // The same place again: that part is gone, so the grasp holds nothing unless another part is within tolerance.
  const bool again = bin.TryGrasp(TruthTcp(X_WO_k, part, 0));
  EXPECT_NE(bin.grasps().back().nearest_instance, k);
  EXPECT_EQ(again, bin.grasps().back().distance_m <= 0.005);
  // The next scan is rendered without it: where instance k was seen, the depth is now farther away (what lay
  // under it, or the floor).
  auto next = bin.Next();
  ASSERT_TRUE(next.ok() && next->has_value()) << next.status();
  const cv::Mat after = cv::imdecode(cv::Mat(1, static_cast<int>((*next)->data.size()), CV_8UC1, (*next)->data.data()),
                                     cv::IMREAD_UNCHANGED);
  ASSERT_EQ(after.type(), CV_16UC1);
  const cv::Mat& labels = bin.scene().instance_id;
  int was_visible = 0, farther = 0;
  for (int v = 0; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) {
      if (labels.at<int32_t>(v, u) != k) continue;
      ++was_visible;
      const float before_m = bin.scene().depth_m.at<float>(v, u);
      if (before_m > 0 && after.at<uint16_t>(v, u) * 1e-4 > before_m + 0.001) ++farther;
    }
  }
  ASSERT_GT(was_visible, 100);
  EXPECT_GT(farther, 0.5 * was_visible);
}

// The physical rule: the TCP inside the part is not enough; the fingers must close across it. The arm-end grasp
// turned 90 deg about the approach (closing along the 70 mm arm, fingers 40 mm apart) puts a finger into the arm:
// the TCP rule held it, the physical one refuses it and says why; the grasp as planned holds.
TEST(SyntheticBinSource, PhysicalRuleRefusesAGraspWhoseFingerLandsInThePart) {
  const v1::Part part = binpick::testing::DemoPart();
  const Eigen::Isometry3d quarter(Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitZ()));
  for (const bool physical : {false, true}) {
    SyntheticBinOptions options = BinOptions(1, 7);
    if (physical) options.gripper = SimulatedGripper{};  // the demo parallel gripper
    auto source = SyntheticBinSource::Create(options);
    ASSERT_TRUE(source.ok()) << source.status();
    SyntheticBinSource& bin = **source;
    ASSERT_EQ(bin.dropped(), 1);
    const Eigen::Isometry3d X_WT = TruthTcp(bin.scene().instances[0].X_WO, part, 0);
    EXPECT_EQ(bin.TryGrasp(X_WT * quarter), !physical);
    if (!physical) continue;
    ASSERT_TRUE(bin.grasps().back().outcome.has_value());
    EXPECT_EQ(*bin.grasps().back().outcome, GraspOutcome::kFingerInPart);
    EXPECT_EQ(bin.grasps().back().intended_instance, 0);
    EXPECT_NE(SimulatedBinReport(bin).find("failed grasps by cause: finger_in_part 1"), std::string::npos)
        << SimulatedBinReport(bin);
    EXPECT_TRUE(bin.TryGrasp(X_WT));
    EXPECT_EQ(*bin.grasps().back().outcome, GraspOutcome::kHeld);
    EXPECT_EQ(bin.in_bin(), 0);
  }
}

// Resettling: a part that lay on the one taken out comes down; without `resettle` it stays where it was, floating.
TEST(SyntheticBinSource, PartsThatLayOnThePartTakenOutComeDownUnlessResettleIsOff) {
  const v1::Part part = binpick::testing::DemoPart();
  absl::StatusOr<std::string> obj = ReadFileContents(DemoFile("l_pipe_joint.obj"));
  ASSERT_TRUE(obj.ok()) << obj.status();
  absl::StatusOr<TriangleMesh> mesh_O = ImportMesh(*obj, MeshFileFormat::kObj, 1e-3);
  ASSERT_TRUE(mesh_O.ok()) << mesh_O.status();
  for (bool resettle : {true, false}) {
    SyntheticBinOptions options = BinOptions(8, 7);
    options.resettle = resettle;
    auto source = SyntheticBinSource::Create(options);
    ASSERT_TRUE(source.ok()) << source.status();
    SyntheticBinSource& bin = **source;
    const std::vector<SyntheticInstance> before = bin.scene().instances;
    // The part whose removal lets the most come down (the engine's own settle on the pile without it).
    int k = -1, most_moved = 0;
    for (int candidate = 0; candidate < bin.dropped(); ++candidate) {
      std::vector<Eigen::Isometry3d> others;
      for (int i = 0; i < bin.dropped(); ++i) {
        if (i != candidate) others.push_back(before[i].X_WO);
      }
      auto settled = SettleInstances(*mesh_O, SyntheticBinParams(), &others);
      ASSERT_TRUE(settled.ok()) << settled.status();
      if (settled->moved > most_moved) most_moved = settled->moved, k = candidate;
    }
    ASSERT_GE(k, 0) << "seed 7 has no part lying on another";
    const int moves_before = bin.settled_moves();
    ASSERT_TRUE(bin.TryGrasp(TruthTcp(before[k].X_WO, part, 0)));
    ASSERT_TRUE(bin.removed()[k]);
    int came_down = 0, unchanged = 0;
    for (int i = 0; i < bin.dropped(); ++i) {
      if (i == k) continue;
      const Eigen::Isometry3d& X_after = bin.scene().instances[i].X_WO;
      if (X_after.translation().z() < before[i].X_WO.translation().z() - 0.002) ++came_down;
      if (X_after.isApprox(before[i].X_WO, 1e-12)) ++unchanged;
    }
    if (resettle) {
      EXPECT_GE(came_down, 1);
      EXPECT_EQ(bin.settled_moves() - moves_before, most_moved);
      EXPECT_EQ(unchanged, bin.dropped() - 1 - most_moved);
    } else {
      EXPECT_EQ(unchanged, bin.dropped() - 1) << "floating parts stay where they were";
      EXPECT_EQ(bin.settled_moves(), 0);
    }
  }
}

// The shaker: the parts left are dropped again, the same count, somewhere else, the same way every run.
TEST(SyntheticBinSource, AShakeDropsThePartsLeftAgainDeterministically) {
  const v1::Part part = binpick::testing::DemoPart();
  std::vector<std::vector<Eigen::Isometry3d>> runs;
  for (int run = 0; run < 2; ++run) {
    auto source = SyntheticBinSource::Create(BinOptions(8, 7));
    ASSERT_TRUE(source.ok()) << source.status();
    SyntheticBinSource& bin = **source;
    ASSERT_TRUE(bin.Next().ok());
    ASSERT_TRUE(bin.TryGrasp(TruthTcp(bin.scene().instances[0].X_WO, part, 0)));
    bin.Release(Eigen::Isometry3d::Identity());
    const std::vector<SyntheticInstance> before = bin.scene().instances;
    EXPECT_EQ(bin.LastShake(), "");
    ASSERT_TRUE(bin.Shake().ok());
    EXPECT_EQ(bin.shakes(), 1);
    EXPECT_EQ(bin.in_bin(), 7);
    EXPECT_EQ(bin.dropped(), 8);
    EXPECT_EQ(bin.delivered(), 1);
    ASSERT_EQ(bin.scene().instances.size(), 7u);
    EXPECT_NE(bin.LastShake().find("7 parts dropped again"), std::string::npos) << bin.LastShake();
    std::vector<Eigen::Isometry3d> after;
    for (const SyntheticInstance& instance : bin.scene().instances) {
      after.push_back(instance.X_WO);
      for (size_t i = 1; i < before.size(); ++i) {
        EXPECT_GT((instance.X_WO.translation() - before[i].X_WO.translation()).norm(), 1e-6) << "part not moved";
      }
      EXPECT_GE(instance.X_WO.translation().z(), 0.0);
    }
    runs.push_back(after);
    // The next scan shows the new pile.
    auto frame = bin.Next();
    ASSERT_TRUE(frame.ok() && frame->has_value()) << frame.status();
    EXPECT_NE((*frame)->label.find("(7 in bin"), std::string::npos) << (*frame)->label;
    EXPECT_GE(bin.visible_in_last_frame(), 4);
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) EXPECT_TRUE(runs[0][i].matrix() == runs[1][i].matrix()) << i;
}

class SyntheticBinE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    client::Client c = server_.NewClient();
    absl::StatusOr<std::string> token = binpick::testing::SetUpDemoBinCell(c);
    ASSERT_TRUE(token.ok()) << token.status();
    token_ = *token;
  }

  CellLoopOptions Loop() const {
    CellLoopOptions o;
    o.cell = "cells/bin";
    o.X_W_place.translation() = Eigen::Vector3d(0.5, 0.3, 0.1);
    o.X_W_place.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    o.max_cycles = 40;
    o.rpc_timeout = std::chrono::milliseconds(30000);
    return o;
  }

  client::Client Vision() const { return server_.NewClient(token_); }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
  std::string token_;
};

TEST_F(SyntheticBinE2E, TheCellLoopEmptiesASyntheticBinOf8PartsOrSaysWhyItStopped) {
  auto source = SyntheticBinSource::Create(BinOptions(8, 7));
  ASSERT_TRUE(source.ok()) << source.status();
  SyntheticBinSource* bin = source->get();
  ASSERT_EQ(bin->dropped(), 8);
  SimulatedRobot robot;
  robot.SetWorld([bin](const Eigen::Isometry3d& X) { return bin->TryGrasp(X); },
                 [bin](const Eigen::Isometry3d& X) { bin->Release(X); });
  client::Client vision = Vision();
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(Loop(), vision, **source, robot, log);
  int misses = 0;
  for (const BinGraspEvent& e : bin->grasps()) misses += e.taken ? 0 : 1;
  std::fprintf(stderr, "%ssynthetic bin: %d dropped, %d delivered, %d left (%d visible), %d misses\n",
               log.str().c_str(), bin->dropped(), bin->delivered(), bin->in_bin(), bin->visible_in_last_frame(),
               misses);
  // The bin ends empty, or the loop stops because nothing left is pickable (and says so).
  if (bin->in_bin() == 0) {
    EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << summary.message;
    EXPECT_NE(summary.message.find("empty"), std::string::npos);
  } else {
    EXPECT_TRUE(summary.stop == StopReason::kNothingPickable || summary.stop == StopReason::kTooManyFailedGrasps ||
                summary.stop == StopReason::kBeltEmpty)
        << StopReasonName(summary.stop) << ": " << summary.message;
    EXPECT_FALSE(summary.message.empty());
  }
  EXPECT_FALSE(summary.stop == StopReason::kVisionError || summary.stop == StopReason::kRobotError ||
               summary.stop == StopReason::kMaxCycles)
      << summary.message;
  // Picks and failures are the simulated world's: every successful pick removed one real part, every failure is a
  // gripper close with no part at the TCP.
  EXPECT_EQ(summary.picks, bin->delivered());
  EXPECT_EQ(summary.picks, bin->dropped() - bin->in_bin());
  EXPECT_EQ(summary.failed_grasps, misses);
  EXPECT_EQ(summary.picks + summary.failed_grasps, static_cast<int>(bin->grasps().size()));
  // Detection and grasp planning are not this test's subject (and are being tuned): at least the first grasp
  // of the untouched bin must hold (it does in the demo), the rest is reported as it comes.
  EXPECT_GE(summary.picks, 1);
  // Every executed grasp was reported to the server.
  client::Client admin = server_.NewClient();
  v1::GetPickStatsRequest stats_request;
  stats_request.set_cell("cells/bin");
  v1::PickStats stats;
  ASSERT_TRUE(admin.picks().GetPickStats(admin.NewContext().get(), stats_request, &stats).ok());
  EXPECT_EQ(stats.attempts(), summary.picks + summary.failed_grasps);
  EXPECT_EQ(stats.successes(), summary.picks);
  EXPECT_GT(summary.vision_ms_median, 0.0);
  EXPECT_GE(summary.total_ms_median, summary.vision_ms_median);
}

// The demo suction cup (data/demo/vacuum_gripper.*, kind VACUUM, 16 mm lip) on the same bin: the loop asks the
// server for the gripper's kind (no gripper_kind set) and drives suction on at the grasp, off at the place; the
// synthetic bin takes the part under the cup. 8 parts (seed 7, resettled): without shakes measured 5 picks in 7
// scans, 0 failed grasps, then nothing_pickable (the 3 left lie flat against or across each other); with up to 10
// shakes in a row the loop shakes when nothing is pickable and the bin ends empty (recognition has a time budget:
// a loaded machine may find less and need more shakes).
TEST_F(SyntheticBinE2E, TheSuctionCupEmptiesASyntheticBinOf8PartsWithSuctionCommandsAndBinShakes) {
  client::Client admin = server_.NewClient();
  v1::CreateGripperRequest cg;
  cg.set_gripper_id("cup");
  cg.mutable_gripper()->set_kind(v1::GRIPPER_KIND_VACUUM);
  *cg.mutable_gripper()->mutable_mesh() = *client::LoadMeshFile(DemoFile("vacuum_gripper.obj"), "mm");
  ASSERT_TRUE(client::LoadSpecFile(DemoFile("vacuum_gripper.spec.json"), cg.mutable_gripper()).ok());
  ASSERT_NEAR(cg.gripper().cup_diameter_m(), 0.016, 1e-12);
  v1::Gripper gripper;
  ASSERT_TRUE(admin.grippers().CreateGripper(admin.NewContext().get(), cg, &gripper).ok());
  auto source = SyntheticBinSource::Create(BinOptions(8, 7));
  ASSERT_TRUE(source.ok()) << source.status();
  SyntheticBinSource* bin = source->get();
  SimulatedRobot robot;
  robot.SetWorld([bin](const Eigen::Isometry3d& X) { return bin->TryGrasp(X); },
                 [bin](const Eigen::Isometry3d& X) { bin->Release(X); });
  client::Client vision = Vision();
  CellLoopOptions options = Loop();
  options.gripper = "grippers/cup";
  options.gripper_kind_from_server = true;  // what a config without "gripper_kind" sets
  options.max_shakes = 10;
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **source, robot, log);
  int misses = 0;
  for (const BinGraspEvent& e : bin->grasps()) misses += e.taken ? 0 : 1;
  std::fprintf(stderr, "%ssynthetic bin: %d dropped, %d delivered, %d left (%d visible), %d misses\n",
               log.str().c_str(), bin->dropped(), bin->delivered(), bin->in_bin(), bin->visible_in_last_frame(),
               misses);
  EXPECT_NE(log.str().find("gripper grippers/cup is vacuum"), std::string::npos) << log.str();
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << StopReasonName(summary.stop) << ": " << summary.message;
  EXPECT_EQ(summary.picks, 8);
  EXPECT_EQ(bin->in_bin(), 0);
  EXPECT_EQ(summary.shakes, bin->shakes());
  EXPECT_GE(summary.shakes, 1) << "seed 7 gets stuck at least once";
  EXPECT_EQ(summary.picks, bin->delivered());
  EXPECT_EQ(summary.failed_grasps, 0);
  EXPECT_EQ(misses, 0);
  // Suction commands only: on at each grasp, off at each place (and once at the start).
  int on = 0, off = 0;
  for (const RecordedCommand& c : robot.commands()) {
    if (c.kind != RecordedCommand::Kind::kGripper) continue;
    EXPECT_TRUE(c.gripper == GripperCommand::kSuctionOn || c.gripper == GripperCommand::kSuctionOff);
    on += c.gripper == GripperCommand::kSuctionOn ? 1 : 0;
    off += c.gripper == GripperCommand::kSuctionOff ? 1 : 0;
  }
  EXPECT_EQ(on, summary.picks + summary.failed_grasps);
  EXPECT_EQ(off, on + 1);
}

// Replay of recorded depth scans: a folder of 16-bit PNGs with the intrinsics JSON beside each (as binpick-synth
// bin writes them) goes to PlanPicks as depth images; the loop ends when the folder is done.
TEST_F(SyntheticBinE2E, ReplaysAFolderOfDepthPngsAsDepthImages) {
  const std::string folder = dir_.file("scans");
  std::filesystem::create_directories(folder);
  for (uint32_t seed : {3u, 4u}) {
    auto scene = binpick::testing::DemoBinScene(seed, 5);
    ASSERT_TRUE(scene.ok()) << scene.status();
    ASSERT_TRUE(WriteDepthPngWithIntrinsics(*scene, folder + "/scan_" + std::to_string(seed) + ".png").ok());
  }
  {
    std::ofstream(folder + "/notes.txt") << "not an image\n";
  }
  auto replay = FolderReplaySource::Open(folder, /*depth=*/true);
  ASSERT_TRUE(replay.ok()) << replay.status();
  ASSERT_EQ((*replay)->files().size(), 2u);
  SimulatedRobot robot;  // no world: every close holds
  client::Client vision = Vision();
  CellLoopOptions options = Loop();
  int replies = 0, with_detections = 0;
  options.on_reply = [&](int, const v1::PlanPicksResponse& reply) {
    ++replies;
    with_detections += reply.detections_size() > 0 ? 1 : 0;
    EXPECT_EQ(reply.frame(), "W");
  };
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **replay, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kReplayFinished) << log.str();
  EXPECT_EQ(summary.cycles, 2);
  EXPECT_EQ(replies, 2);
  EXPECT_EQ(with_detections, 2) << log.str();
  EXPECT_NE(log.str().find("scan_3.png"), std::string::npos);
  // A depth PNG without intrinsics is a sensor error that says what is missing.
  std::filesystem::remove(folder + "/scan_4.json");
  auto again = FolderReplaySource::Open(folder, /*depth=*/true);
  ASSERT_TRUE(again.ok());
  SimulatedRobot robot2;
  std::ostringstream log2;
  options.on_reply = nullptr;
  const CellRunSummary s2 = RunCellLoop(options, vision, **again, robot2, log2);
  EXPECT_EQ(s2.stop, StopReason::kSensorError);
  EXPECT_NE(s2.message.find("no intrinsics for"), std::string::npos) << s2.message;
}

// The binary with a synthetic_bin configuration (the shape of data/demo/bin_cell_loop.json).
TEST_F(SyntheticBinE2E, TheBinpickCellBinaryRunsASyntheticBinFromAJsonConfig) {
  const std::string config = dir_.file("bin.json");
  {
    std::ofstream out(config);
    out << "{\"server\":\"" << server_.address() << "\",\"token\":\"" << token_ << "\",\"cell\":\"cells/bin\","
        << "\"part\":\"parts/l-joint\",\"gripper\":\"grippers/pg\",\"rpc_timeout_s\":30,"
        << "\"place_X_WT\":{\"position_m\":[0.5,0.3,0.1],\"quaternion_wxyz\":[0,1,0,0]},"
        << "\"sensor\":{\"kind\":\"synthetic_bin\",\"mesh\":\"" << DemoFile("l_pipe_joint.obj")
        << "\",\"units\":\"mm\",\"parts\":3,\"seed\":5},\"robot\":{\"kind\":\"simulated\"},\"max_cycles\":12,"
        << "\"picks_per_scan\":3}";
  }
  const std::string out_file = dir_.file("bin.out");
  const int rc =
      std::system((std::string(BINPICK_CELL_PATH) + " --config " + config + " > " + out_file + " 2>&1").c_str());
  const std::string output = ReadFileContents(out_file).value_or("(no output file)");
  std::fprintf(stderr, "%s", output.c_str());
  EXPECT_NE(output.find("sensor synthetic bin: 3 of 3 parts dropped"), std::string::npos) << output;
  EXPECT_NE(output.find("summary: stopped:"), std::string::npos) << output;
  EXPECT_NE(output.find("synthetic bin: 3 dropped"), std::string::npos) << output;
  EXPECT_TRUE(WEXITSTATUS(rc) == 0 || output.find("stopped: nothing_pickable") != std::string::npos ||
              output.find("stopped: too_many_failed_grasps") != std::string::npos)
      << output;
  // A synthetic bin without a mesh is refused with the field named.
  {
    std::ofstream out(config);
    out << "{\"cell\":\"cells/bin\",\"place_X_WT\":{\"position_m\":[0,0,0]},\"sensor\":{\"kind\":\"synthetic_bin\"},"
        << "\"robot\":{\"kind\":\"simulated\"}}";
  }
  const int bad =
      std::system((std::string(BINPICK_CELL_PATH) + " --config " + config + " > " + out_file + " 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(bad), 2);
  const std::string bad_output = ReadFileContents(out_file).value_or("(no output file)");
  EXPECT_NE(bad_output.find("sensor.mesh"), std::string::npos) << bad_output;
}

}  // namespace
}  // namespace binpick::cell
