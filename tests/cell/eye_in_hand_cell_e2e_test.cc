// The simulated eye-in-hand cell end to end: a depth sensor on the simulated robot's flange (the synthetic bin
// renders every scan from X_WS = X_WE * X_ES_true), a hand-eye calibration SOLVED by `binpick calibrate hand-eye
// --mode eye-in-hand` from simulated stations with robot and pattern-measurement noise (never the true X_ES), and
// the cell loop scanning from two stations, sending the flange pose with each scan, until the bin is empty; the real
// binpickd on loopback with a temporary SQLite file. Every pick's TCP is compared with the ground truth at the TCP.
// BINPICK_EIH_PARTS (default 4) and BINPICK_EIH_SEED (default 7) make the longer run by hand (docs/eye-in-hand.md).

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/str_format.h"
#include "clients/cell/cell_loop.h"
#include "clients/cell/proto_convert.h"
#include "clients/cell/simulated_robot.h"
#include "clients/cell/synthetic_bin_source.h"
#include "clients/cpp/resource_files.h"
#include "engine/common/file_contents.h"
#include "engine/common/percentile.h"
#include "engine/mesh/mesh_import.h"
#include "engine/recognition3d/part_symmetry.h"
#include "tests/cell/bin_cell_fixture.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;
using binpick::testing::BinpickdProcess;
using binpick::testing::DemoFile;
using binpick::testing::TempDir;

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

Eigen::Isometry3d Rotated(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = p;
  X.linear() = R;
  return X;
}

// The camera on the flange: 80 mm beside the flange axis, 40 mm along the tool direction, its optical axis +Z_S
// tilted 3 deg from the tool axis +Z_E, turned 90 deg about it.
Eigen::Isometry3d TrueX_ES() {
  return Rotated(Eigen::Vector3d(0.08, 0.01, 0.04),
                 (Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())).toRotationMatrix());
}

// The gripper's TCP 200 mm out along the flange's +Z.
Eigen::Isometry3d X_ET() { return Rotated(Eigen::Vector3d(0, 0, 0.2), Eigen::Matrix3d::Identity()); }

// Straight down (+Z_S = -Z_W) from `p_W`, tilted by `tilt_rad` about world Y.
Eigen::Isometry3d DownFrom(const Eigen::Vector3d& p_W, double tilt_rad) {
  return Rotated(p_W, (Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix());
}

// Two scan stations: the flange poses that put the camera 0.62 m above the bin floor, 60 mm either side of the
// centre along X, tilted 5 deg towards it.
std::vector<Eigen::Isometry3d> ScanStations() {
  return {DownFrom(Eigen::Vector3d(-0.06, 0.0, 0.62), -5.0 * M_PI / 180) * TrueX_ES().inverse(),
          DownFrom(Eigen::Vector3d(0.06, 0.0, 0.62), 5.0 * M_PI / 180) * TrueX_ES().inverse()};
}

std::string PoseMmWxyz(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d p = 1e3 * X.translation();
  const Eigen::Quaterniond q(X.linear());
  return absl::StrFormat("%.4f,%.4f,%.4f,%.8f,%.8f,%.8f,%.8f", p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z());
}

// The hand-eye stations a robot records: 16 flange poses looking at a pattern fixed beside the bin from about
// 0.45 m, tilted up to ~25 deg about varied axes and rolled +-60 deg. The robot reports its flange with 0.1 mm /
// 1e-4 rad noise (repeatability of a 6-axis arm), the sensor measures the pattern with 0.05 mm / 2e-4 rad.
std::string HandEyeStationsCsv(uint32_t seed) {
  const Eigen::Isometry3d X_WP = Rotated(Eigen::Vector3d(0.45, 0.05, 0.0), Eigen::Matrix3d::Identity());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(-0.45, 0.45), roll(-1.05, 1.05), shift(-0.08, 0.08);
  std::normal_distribution<double> robot_t(0, 1e-4), robot_r(0, 1e-4), sensor_t(0, 5e-5), sensor_r(0, 2e-4);
  auto jitter = [&](Eigen::Isometry3d X, std::normal_distribution<double>& nt, std::normal_distribution<double>& nr) {
    X.translation() += Eigen::Vector3d(nt(rng), nt(rng), nt(rng));
    const Eigen::Vector3d w(nr(rng), nr(rng), nr(rng));
    X.linear() = X.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    return X;
  };
  std::ostringstream csv;
  csv << "# simulated eye-in-hand stations: flange X_WE (robot), pattern X_SP (sensor)\n";
  for (int i = 0; i < 16; ++i) {
    const Eigen::Matrix3d R_WS = (Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ())).toRotationMatrix();
    // The camera 0.45 m from the pattern centre along its optical axis, so the pattern stays in view.
    const Eigen::Vector3d p_WS = X_WP.translation() + Eigen::Vector3d(shift(rng), shift(rng), 0) -
                                 0.45 * R_WS.col(2);
    const Eigen::Isometry3d X_WS = Rotated(p_WS, R_WS);
    const Eigen::Isometry3d X_WE = X_WS * TrueX_ES().inverse();
    const Eigen::Isometry3d X_SP = X_WS.inverse() * X_WP;
    csv << PoseMmWxyz(jitter(X_WE, robot_t, robot_r)) << "," << PoseMmWxyz(jitter(X_SP, sensor_t, sensor_r)) << "\n";
  }
  return csv.str();
}

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

class EyeInHandCellE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    client::Client c = server_.NewClient();
    binpick::testing::PlantCatalog catalog;
    ASSERT_TRUE(binpick::testing::CreatePlantCatalog(c, &catalog).ok());
    v1::Cell cell;
    ASSERT_TRUE(binpick::testing::CreateDemoBinCell(c, "wrist", &cell).ok());
    token_ = cell.token();
    // The TCP pose of every grasp point in O: X_OT = X_OG * X_GT (the demo gripper's X_GT).
    const Eigen::Isometry3d X_GT = *IsometryFromProto(catalog.gripper.x_gt());
    for (const v1::GraspPoint& g : catalog.part.grasp_points()) {
      true_tcps_O_.push_back(*IsometryFromProto(g.x_og()) * X_GT);
    }
    ASSERT_FALSE(true_tcps_O_.empty());
  }

  // `binpick calibrate hand-eye --mode eye-in-hand` on the simulated stations; the stored calibration.
  v1::Calibration SolveHandEye() {
    const std::string csv = dir_.file("stations.csv");
    std::ofstream(csv) << HandEyeStationsCsv(EnvInt("BINPICK_EIH_SEED", 7) + 100);
    const binpick::testing::CommandResult r = binpick::testing::RunCommand(
        std::string(BINPICK_CLI_PATH) + " --server " + server_.address() + " --token '" +
        binpick::testing::kAdminToken + "' calibrate hand-eye --cell wrist --samples " + csv +
        " --mode eye-in-hand --id hand-eye");
    EXPECT_EQ(r.exit_code, 0) << r.out;
    std::fprintf(stderr, "%s", r.out.c_str());
    client::Client c = server_.NewClient();
    v1::GetCalibrationRequest get;
    get.set_name("cells/wrist/calibrations/hand-eye");
    v1::Calibration calibration;
    const grpc::Status s = c.calibrations().GetCalibration(c.NewContext().get(), get, &calibration);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return calibration;
  }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
  std::string token_;
  std::vector<Eigen::Isometry3d> true_tcps_O_;
};

// What the world held at each gripper close: the instance taken (if any) at its true pose.
struct CloseTruth {
  bool taken = false;
  Eigen::Isometry3d X_WO_true = Eigen::Isometry3d::Identity();
};

TEST_F(EyeInHandCellE2E, AWristCameraCellWithASolvedHandEyeCalibrationEmptiesTheBinWithinTwoMillimetres) {
  const v1::Calibration hand_eye = SolveHandEye();
  ASSERT_TRUE(hand_eye.has_x_es());
  ASSERT_TRUE(hand_eye.active());
  const Eigen::Isometry3d X_ES_solved = *IsometryFromProto(hand_eye.x_es());
  const double x_es_mm = 1e3 * (X_ES_solved.translation() - TrueX_ES().translation()).norm();
  const double x_es_deg = AngleDeg(X_ES_solved.linear(), TrueX_ES().linear());
  ASSERT_GT(x_es_mm + x_es_deg, 0.0) << "the solved X_ES must come from noisy stations, not be the truth";
  EXPECT_LT(x_es_mm, 1.0);
  EXPECT_LT(x_es_deg, 0.1);

  SyntheticBinOptions bin_options;
  bin_options.mesh_path = DemoFile("l_pipe_joint.obj");
  bin_options.parts = EnvInt("BINPICK_EIH_PARTS", 4);
  bin_options.seed = static_cast<uint32_t>(EnvInt("BINPICK_EIH_SEED", 7));
  bin_options.X_ES = TrueX_ES();
  auto source = SyntheticBinSource::Create(bin_options);
  ASSERT_TRUE(source.ok()) << source.status();
  SyntheticBinSource* bin = source->get();
  SimulatedRobotOptions robot_options;
  robot_options.X_ET = X_ET();
  SimulatedRobot robot(robot_options);
  std::vector<CloseTruth> closes;
  robot.SetWorld(
      [bin, &closes](const Eigen::Isometry3d& X_WT) {
        const std::vector<SyntheticInstance> before = bin->scene().instances;
        CloseTruth truth;
        truth.taken = bin->TryGrasp(X_WT);
        if (truth.taken) truth.X_WO_true = before[bin->grasps().back().nearest_instance].X_WO;
        closes.push_back(truth);
        return truth.taken;
      },
      [bin](const Eigen::Isometry3d& X) { bin->Release(X); });
  bin->SetFlange([&robot] { return robot.FlangePoseAtCapture(); });

  CellLoopOptions options;
  options.cell = "cells/wrist";
  options.X_W_place = DownFrom(Eigen::Vector3d(0.5, 0.3, 0.1), 0);
  options.max_cycles = 6 * bin_options.parts + 10;
  options.max_shakes = 5;
  options.rpc_timeout = std::chrono::milliseconds(30000);
  options.scan_stations = ScanStations();
  options.X_ET = X_ET();
  std::vector<v1::PlanPicksResponse> replies;
  options.on_reply = [&replies](int, const v1::PlanPicksResponse& reply) { replies.push_back(reply); };
  client::Client vision = server_.NewClient(token_);
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **source, robot, log);
  std::fprintf(stderr, "%s", log.str().c_str());

  // Every scan was mapped with the wrist pose: the reply's X_WS is the flange pose at capture times the solved X_ES.
  ASSERT_FALSE(replies.empty());
  for (size_t i = 0; i < replies.size(); ++i) {
    const Eigen::Isometry3d X_WS = *IsometryFromProto(replies[i].x_ws());
    const Eigen::Isometry3d expected = options.scan_stations[i % 2] * X_ES_solved;
    EXPECT_LT((X_WS.translation() - expected.translation()).norm(), 1e-6) << "scan " << i + 1;
    EXPECT_EQ(replies[i].calibration(), "cells/wrist/calibrations/hand-eye");
  }

  // TCP error of every executed grasp against the truth: the distance from the commanded TCP to the nearest TCP
  // position of a true grasp (any grasp point of the part on the true instance, over the part's symmetries: the
  // L-joint is nearly symmetric under a flip, and a flipped detection whose grasp lands on the flipped grasp
  // point is a correct pick). Also the error for the same grasp point only, and the part that is the hand-eye
  // calibration's: where that TCP point really lies when the solved X_ES maps it and the true one is right.
  absl::StatusOr<std::string> obj = ReadFileContents(DemoFile("l_pipe_joint.obj"));
  ASSERT_TRUE(obj.ok());
  const TriangleMesh mesh_O = *ImportMesh(*obj, MeshFileFormat::kObj, 1e-3);
  const absl::StatusOr<PartSymmetries> symmetries = FindPartSymmetries(mesh_O);
  ASSERT_TRUE(symmetries.ok()) << symmetries.status();
  std::vector<double> tcp_mm, same_point_mm, calibration_mm;
  size_t close = 0;
  for (const CycleRecord& r : summary.records) {
    if (r.outcome != "picked" && r.outcome != "grasp_failed") continue;
    ASSERT_LT(close, closes.size());
    const CloseTruth truth = closes[close++];
    if (!truth.taken) continue;
    ASSERT_LE(r.cycle, static_cast<int>(replies.size()));
    const v1::PlanPicksResponse& reply = replies[r.cycle - 1];
    const Eigen::Isometry3d X_WO_est = *IsometryFromProto(reply.detections(r.detection_id).x_wo());
    const Eigen::Vector3d p_WT = r.X_WT.translation();
    const Eigen::Vector3d p_OT = X_WO_est.inverse() * p_WT;
    double same_point = 1e9, nearest = 1e9;
    for (const Eigen::Isometry3d& X_OO : symmetries->elements) {
      same_point = std::min(same_point, (truth.X_WO_true * X_OO * p_OT - p_WT).norm());
      for (const Eigen::Isometry3d& X_OT : true_tcps_O_) {
        nearest = std::min(nearest, (truth.X_WO_true * X_OO * X_OT.translation() - p_WT).norm());
      }
    }
    same_point_mm.push_back(1e3 * same_point);
    tcp_mm.push_back(1e3 * nearest);
    // Where the error comes from: the detection's pose error against the truth (over the symmetries), its quality.
    double pose_mm = 1e9, pose_deg = 1e9;
    for (const Eigen::Isometry3d& X_OO : symmetries->elements) {
      const Eigen::Isometry3d X_WO_sym = truth.X_WO_true * X_OO;
      const double mm = 1e3 * (X_WO_sym.translation() - X_WO_est.translation()).norm();
      if (mm < pose_mm) pose_mm = mm, pose_deg = AngleDeg(X_WO_sym.linear(), X_WO_est.linear());
    }
    const v1::Detection& d = reply.detections(r.detection_id);
    std::printf("[ pick     ] scan %d (station %d) pick %d: detection %d of %d, inlier %.3f visible %.3f, pose off "
                "%.2f mm / %.2f deg, grasp %s, TCP %.2f mm\n",
                r.cycle, (r.cycle - 1) % 2 + 1, r.pick_in_scan, r.detection_id, reply.detections_size(),
                d.inlier_fraction(), d.visible_fraction(), pose_mm, pose_deg, r.grasp_point.c_str(), 1e3 * nearest);
    const Eigen::Isometry3d X_WE = options.scan_stations[(r.cycle - 1) % 2];
    const Eigen::Vector3d p_S = (X_WE * X_ES_solved).inverse() * p_WT;
    calibration_mm.push_back(1e3 * (X_WE * TrueX_ES() * p_S - p_WT).norm());
  }
  std::printf("[ figures  ] eye-in-hand: X_ES solved %.3f mm / %.4f deg from the truth; %d of %d parts picked in %d "
              "scans (%d shakes, %d failed grasps); TCP to the nearest true grasp over %zu picks: median %.2f, p90 "
              "%.2f, max %.2f mm (same grasp point: median %.2f, max %.2f mm); of it the hand-eye calibration's: "
              "median %.3f, max %.3f mm\n",
              x_es_mm, x_es_deg, bin->delivered(), bin->dropped(), summary.cycles, summary.shakes,
              summary.failed_grasps, tcp_mm.size(), Percentile(tcp_mm, 0.5), Percentile(tcp_mm, 0.9),
              Percentile(tcp_mm, 1.0), Percentile(same_point_mm, 0.5), Percentile(same_point_mm, 1.0),
              Percentile(calibration_mm, 0.5), Percentile(calibration_mm, 1.0));
  for (double e : tcp_mm) std::printf("%.2f ", e);
  std::printf("mm (TCP error per pick)\n");
  EXPECT_EQ(summary.stop, StopReason::kBeltEmpty) << StopReasonName(summary.stop) << ": " << summary.message;
  EXPECT_EQ(bin->in_bin(), 0);
  EXPECT_EQ(summary.picks, bin->dropped());
  ASSERT_EQ(static_cast<int>(tcp_mm.size()), summary.picks);
  for (double e : tcp_mm) EXPECT_LT(e, 2.0);
  for (double e : calibration_mm) EXPECT_LT(e, 1.0);
}

// The same cell without a flange pose is refused by the server with what is missing, and the loop stops without a
// move: a cell loop that is not configured for the wrist camera cannot pick with it.
TEST_F(EyeInHandCellE2E, ALoopWithoutScanStationsStopsOnTheServersMissingFlangePoseError) {
  ASSERT_TRUE(SolveHandEye().has_x_es());
  SyntheticBinOptions bin_options;
  bin_options.mesh_path = DemoFile("l_pipe_joint.obj");
  bin_options.parts = 2;
  bin_options.X_ES = TrueX_ES();
  auto source = SyntheticBinSource::Create(bin_options);
  ASSERT_TRUE(source.ok()) << source.status();
  SimulatedRobot robot;
  ASSERT_TRUE(robot.Connect().ok());
  ASSERT_TRUE(robot.MoveJ(ScanStations()[0] * X_ET(), {}).ok());  // where the camera sees the bin
  (*source)->SetFlange([&robot] { return robot.FlangePoseAtCapture(); });
  CellLoopOptions options;
  options.cell = "cells/wrist";
  options.X_W_place = DownFrom(Eigen::Vector3d(0.5, 0.3, 0.1), 0);
  options.rpc_timeout = std::chrono::milliseconds(30000);
  client::Client vision = server_.NewClient(token_);
  std::ostringstream log;
  const size_t commands_before = robot.commands().size();
  const CellRunSummary summary = RunCellLoop(options, vision, **source, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kVisionError) << summary.message;
  EXPECT_NE(summary.message.find("x_we"), std::string::npos) << summary.message;
  EXPECT_EQ(summary.picks, 0);
  for (size_t i = commands_before; i < robot.commands().size(); ++i) {
    EXPECT_EQ(robot.commands()[i].kind, RecordedCommand::Kind::kGripper) << "only the initial gripper open";
  }
}

}  // namespace
}  // namespace binpick::cell
