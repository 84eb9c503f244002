// The calibration solvers beyond point pairs through the real binpickd and the real CLI: per-area sensor -> world
// on a warped synthetic sensor (and PlanPicks using it), hand-eye (both set-ups) from synthetic stations, sensor
// -> world from the sphere pattern found in a synthetic cloud, the drift check from a cloud, and bad input
// (nothing stored).


#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <tuple>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "engine/calibration/pattern_calibration.h"
#include "engine/calibration/per_area_calibration.h"
#include "engine/calibration/rigid_point_fit.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/synthetic_bin.h"
#include "server/proto_convert.h"
#include "server/sensor_to_world_mapping.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;
constexpr double kMm = 1e-3;
constexpr double kDeg = M_PI / 180.0;

// The bin's inner rectangle in world: 600 x 400 mm centred at (0.8, -0.1).
constexpr double kX0 = 0.5, kX1 = 1.1, kY0 = -0.3, kY1 = 0.1;

Eigen::Isometry3d SensorX_WS() {  // 1.2 m above the bin, looking down, yawed and tilted a little
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(M_PI - 0.08, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  X_WS.translation() = Eigen::Vector3d(0.8, -0.1, 1.2);
  return X_WS;
}

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() / kDeg;
}

Eigen::Isometry3d Pose(const v1::Pose& p) { return *server::PoseFromProto(p, "test"); }

// A swivel-unit scanner's systematic error at a world point (metres): an encoder nonlinearity along the scan
// direction X, a cross-scan wobble and a depth bow; up to about 3 mm over the bin.
Eigen::Vector3d Warp(const Eigen::Vector3d& p_W) {
  const double u = (p_W.x() - kX0) / (kX1 - kX0), v = (p_W.y() - kY0) / (kY1 - kY0);
  return Eigen::Vector3d(3.0 * kMm * std::sin(M_PI * u), 1.0 * kMm * std::sin(2 * M_PI * u) * (0.5 + v),
                         3.0 * kMm * (2 * u - 1) * (2 * u - 1) + 1.5 * kMm * std::sin(M_PI * v));
}

// What the warped sensor at X_WS reports for a world point (noise free).
Eigen::Vector3d WarpedMeasure(const Eigen::Isometry3d& X_WS, const Eigen::Vector3d& p_W) {
  return X_WS.inverse() * (p_W + Warp(p_W));
}

v1::SensorWorldPair Pair(const Eigen::Vector3d& p_S, const Eigen::Vector3d& p_W) {
  v1::SensorWorldPair p;
  p.set_sensor_x_mm(p_S.x() / kMm);
  p.set_sensor_y_mm(p_S.y() / kMm);
  p.set_sensor_z_mm(p_S.z() / kMm);
  p.set_world_x_mm(p_W.x() / kMm);
  p.set_world_y_mm(p_W.y() / kMm);
  p.set_world_z_mm(p_W.z() / kMm);
  return p;
}

// Pattern points on a 50 mm grid over the bin, alternately at 0 and 60 mm height, seen by the warped sensor
// (0.2 mm noise) and touched by the robot (0.1 mm).
v1::SolvePerAreaRequest PerAreaPairs(const Eigen::Isometry3d& X_WS, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nS(0.0, 0.2 * kMm), nW(0.0, 0.1 * kMm);
  v1::SolvePerAreaRequest req;
  req.set_parent("cells/bin");
  req.set_calibration_id("areas");
  int k = 0;
  for (double x = kX0; x <= kX1 + 1e-9; x += 0.05) {
    for (double y = kY0; y <= kY1 + 1e-9; y += 0.05, ++k) {
      const Eigen::Vector3d p_W(x, y, (k % 2) * 0.06);
      *req.add_pairs() = Pair(WarpedMeasure(X_WS, p_W) + Eigen::Vector3d(nS(rng), nS(rng), nS(rng)),
                              p_W + Eigen::Vector3d(nW(rng), nW(rng), nW(rng)));
    }
  }
  return req;
}

// The taught pattern frame: lying in the bin, yawed.
Eigen::Isometry3d PatternX_WP() {
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  X_WP.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WP.translation() = Eigen::Vector3d(0.55, -0.28, 0.06);
  return X_WP;
}

// X_WP as taught by touching the 6 sphere centres with a cup tool (per-axis robot noise 0.1 mm) and fitting the
// layout to the touched points (the README's recommended way). (The 3-point user-frame method with the same
// noise gives up to ~0.05 deg: its short baselines make it less accurate.)
Eigen::Isometry3d TaughtX_WP(const Eigen::Isometry3d& X_WP, uint32_t seed) {
  const SpherePattern pattern = DefaultSpherePattern();
  std::mt19937 rng(seed);
  std::normal_distribution<double> robot(0.0, 0.1 * kMm);
  std::vector<Eigen::Vector3d> touched_W;
  for (const Eigen::Vector3d& p_PC : pattern.p_PC) {
    touched_W.push_back(X_WP * p_PC + Eigen::Vector3d(robot(rng), robot(rng), robot(rng)));
  }
  absl::StatusOr<RigidPointFit> fit = FitRigidTransform(pattern.p_PC, touched_W);  // "S" = P here
  return fit.ok() ? fit->X_WS : Eigen::Isometry3d::Identity();
}

// What a 3D sensor at the origin of S sees of the default sphere pattern at X_SP: rays through a 2 mm grid over
// the plate, each hitting the nearest sphere or the plate top (30 mm below the sphere centres), with Gaussian
// noise per axis (metres).
std::vector<Eigen::Vector3f> PatternCloud_S(const Eigen::Isometry3d& X_SP, double sigma_m, uint32_t seed) {
  const SpherePattern pattern = DefaultSpherePattern();
  constexpr double kCentreHeight = 0.030;
  std::vector<Eigen::Vector3d> centres_S;
  for (const Eigen::Vector3d& p_PC : pattern.p_PC) centres_S.push_back(X_SP * p_PC);
  const double r = pattern.sphere_radius_m;
  const Eigen::Vector3d n_S = X_SP.linear().col(2);
  const Eigen::Vector3d o_S = X_SP * Eigen::Vector3d(0, 0, -kCentreHeight);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_m);
  std::vector<Eigen::Vector3f> cloud;
  for (double x = -0.05; x <= 0.59; x += 0.002) {
    for (double y = -0.05; y <= 0.39; y += 0.002) {
      const Eigen::Vector3d u = (X_SP * Eigen::Vector3d(x, y, -kCentreHeight)).normalized();
      double t = n_S.dot(o_S) / n_S.dot(u);
      for (const Eigen::Vector3d& c : centres_S) {
        const double b = u.dot(c);
        const double disc = b * b - (c.squaredNorm() - r * r);
        if (disc >= 0.0) t = std::min(t, b - std::sqrt(disc));
      }
      cloud.push_back((t * u + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))).cast<float>());
    }
  }
  return cloud;
}

v1::PointCloud PackedMm(const std::vector<Eigen::Vector3f>& cloud_m) {
  std::vector<Eigen::Vector3f> mm;
  for (const Eigen::Vector3f& p : cloud_m) mm.push_back(p * 1000.0f);
  v1::PointCloud c;
  c.set_points_xyz_f32(PackXyz(mm));
  c.set_unit(v1::LENGTH_UNIT_MILLIMETRE);
  return c;
}

void WritePlyMm(const std::string& path, const std::vector<Eigen::Vector3f>& cloud_m) {
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\nelement vertex " << cloud_m.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const Eigen::Vector3f& p : cloud_m) out << p.x() * 1000 << " " << p.y() * 1000 << " " << p.z() * 1000 << "\n";
}

std::string PoseMmWxyz(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f", X.translation().x() / kMm,
                X.translation().y() / kMm, X.translation().z() / kMm, q.w(), q.x(), q.y(), q.z());
  return buf;
}

// Largest mapping error over the bin's corners (at 0 and 300 mm height) between two sensor poses (mm).
double BinErrorMm(const Eigen::Isometry3d& X_WS_true, const Eigen::Isometry3d& X_WS) {
  double worst = 0.0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p_W(i & 1 ? kX1 : kX0, i & 2 ? kY1 : kY0, i & 4 ? 0.3 : 0.0);
    worst = std::max(worst, (X_WS * (X_WS_true.inverse() * p_W) - p_W).norm() / kMm);
  }
  return worst;
}

using CliResult = CommandResult;

class CalibrationSolversE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    client::Client c = server_.NewClient();
    v1::CreateCellRequest cc;
    cc.set_cell_id("bin");
    for (double v : {0.6, 0.4, 0.3}) cc.mutable_cell()->mutable_bin()->add_inner_size_m(v);
    *cc.mutable_cell()->mutable_bin()->mutable_x_wb() =
        server::PoseToProto(Eigen::Isometry3d(Eigen::Translation3d(0.8, -0.1, 0.0)));
    v1::Cell cell;
    ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
  }

  CliResult Cli(const std::string& args) {
    const std::string command = std::string(BINPICK_CLI_PATH) + " --server " + server_.address() + " --token '" +
                                kAdminToken + "' " + args;
    return RunCommand(command);
  }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
};

// ---- per-area ----

// The warp is up to ~3 mm and bends over the bin; 100 mm areas (6 x 4, the engine's default grid for a 600 x 400
// mm bin) follow it 3x better than one transform; 200 x 133 mm areas (3 x 3) about 2x.
TEST_F(CalibrationSolversE2E, PerAreaBeatsTheSingleTransformThreeTimesOnAWarpedSensor) {
  client::Client c = server_.NewClient();
  const Eigen::Isometry3d X_WS = SensorX_WS();
  v1::SolvePerAreaRequest req = PerAreaPairs(X_WS, 1);
  for (const auto& [nx, ny, min_gain] : {std::tuple{3, 3, 1.8}, std::tuple{6, 4, 3.0}}) {
    req.set_calibration_id(absl::StrCat("areas-", nx, "x", ny));
    req.set_areas_x(nx);
    req.set_areas_y(ny);
    v1::Calibration reply;
    const grpc::Status s = c.calibrations().SolvePerArea(c.NewContext().get(), req, &reply);
    ASSERT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(reply.name(), "cells/bin/calibrations/" + req.calibration_id());
    EXPECT_EQ(reply.kind(), v1::CALIBRATION_KIND_PER_AREA);
    EXPECT_TRUE(reply.active());
    ASSERT_EQ(reply.areas_size(), nx * ny);
    EXPECT_EQ(reply.residuals_mm_size(), req.pairs_size());
    // The grid defaults to the bin's rectangle.
    EXPECT_NEAR(reply.grid_min_m(0), kX0, 1e-9);
    EXPECT_NEAR(reply.grid_max_m(1), kY1, 1e-9);
    std::printf("[ figures  ] per-area %dx%d on %d pattern points: rms %.3f mm per area vs %.3f mm single (%.1fx)\n",
                nx, ny, req.pairs_size(), reply.rms_mm(), reply.single_transform_rms_mm(),
                reply.single_transform_rms_mm() / reply.rms_mm());
    EXPECT_LE(min_gain * reply.rms_mm(), reply.single_transform_rms_mm());

    // The stored calibration on held-out points anywhere in the bin volume (noise free).
    v1::GetCalibrationRequest get;
    get.set_name(reply.name());
    v1::Calibration stored;
    ASSERT_TRUE(c.calibrations().GetCalibration(c.NewContext().get(), get, &stored).ok());
    absl::StatusOr<SensorToWorldMapping> mapping = server::SensorToWorldMappingFromCalibration(stored);
    ASSERT_TRUE(mapping.ok()) << mapping.status();
    ASSERT_TRUE(mapping->per_area());
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> ux(kX0, kX1), uy(kY0, kY1), uz(0.0, 0.06);
    double sum2_single = 0.0, sum2_area = 0.0;
    constexpr int kHeldOut = 2000;
    for (int i = 0; i < kHeldOut; ++i) {
      const Eigen::Vector3d p_W(ux(rng), uy(rng), uz(rng));
      const Eigen::Vector3d p_S = WarpedMeasure(X_WS, p_W);
      sum2_single += (mapping->X_WS() * p_S - p_W).squaredNorm();
      sum2_area += (mapping->MapPoint(p_S) - p_W).squaredNorm();
    }
    const double held_single = std::sqrt(sum2_single / kHeldOut) / kMm;
    const double held_area = std::sqrt(sum2_area / kHeldOut) / kMm;
    std::printf("[ figures  ]   held-out bin points: rms %.3f mm per area vs %.3f mm single (%.1fx)\n", held_area,
                held_single, held_single / held_area);
    EXPECT_LE(min_gain * held_area, held_single);
  }

  // The drift check now compares against the per-area calibration PlanPicks would use.
  v1::VerifySensorToWorldRequest verify;
  verify.mutable_measurement()->set_parent("cells/bin");
  for (const auto& p : req.pairs()) *verify.mutable_measurement()->add_pairs() = p;
  verify.mutable_measurement()->set_inlier_threshold_mm(10);
  v1::CalibrationDrift drift;
  ASSERT_TRUE(c.calibrations().VerifySensorToWorld(c.NewContext().get(), verify, &drift).ok());
  EXPECT_EQ(drift.calibration(), "cells/bin/calibrations/areas-6x4");
  EXPECT_FALSE(drift.alarm());
}

TEST_F(CalibrationSolversE2E, PerAreaThroughTheCliPrintsBothFigures) {
  const v1::SolvePerAreaRequest req = PerAreaPairs(SensorX_WS(), 3);
  const std::string csv = dir_.file("areas.csv");
  {
    std::ofstream out(csv);
    out << "sensor_x_mm,sensor_y_mm,sensor_z_mm,world_x_mm,world_y_mm,world_z_mm\n";
    for (const auto& p : req.pairs()) {
      out << p.sensor_x_mm() << "," << p.sensor_y_mm() << "," << p.sensor_z_mm() << "," << p.world_x_mm() << ","
          << p.world_y_mm() << "," << p.world_z_mm() << "\n";
    }
  }
  const CliResult text = Cli("calibrate areas --cell cells/bin --pairs " + csv + " --grid 3x3 --id a1");
  ASSERT_EQ(text.exit_code, 0) << text.out;
  EXPECT_NE(text.out.find("3x3 areas"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("for one transform"), std::string::npos) << text.out;
  const CliResult json = Cli("--json calibrate areas --cell bin --pairs " + csv + " --grid 4x2 --id a2");
  ASSERT_EQ(json.exit_code, 0) << json.out;
  const nlohmann::json cal = nlohmann::json::parse(json.out);
  EXPECT_EQ(cal["areas"].size(), 8u);
  EXPECT_EQ(cal["areas_x"], 4);
  EXPECT_GT(cal["single_transform_rms_mm"].get<double>(), cal["rms_mm"].get<double>());
  EXPECT_EQ(Cli("calibrate areas --cell bin --pairs " + csv + " --grid 3by3").exit_code, 2);
}

// PlanPicks for a cell whose newest active sensor -> world calibration is per-area maps the detections with it.
// A rigid calibration equal to the per-area one's global transform gives the same search (same bin ROI in S), so
// the same instances X_SO = X_WS_global^-1 * X_WO; with the per-area one active they must come back at the
// per-area MapPose(X_SO) instead, a few mm away.
TEST_F(CalibrationSolversE2E, PlanPicksMapsDetectionsWithTheActivePerAreaCalibration) {
  client::Client c = server_.NewClient();
  const v1::Part demo = DemoPart();
  const TriangleMesh mesh_O = *ImportMesh(demo.mesh().data(), MeshFileFormat::kObj, 1e-3);
  SyntheticBinParams params;
  params.seed = 3;
  params.num_instances = 4;
  absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(mesh_O, params);
  ASSERT_TRUE(scene.ok()) << scene.status();
  v1::CreatePartRequest cp;
  cp.set_part_id("l-joint");
  *cp.mutable_part() = demo;
  v1::Part part;
  ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), cp, &part).ok());
  v1::CreateCellRequest cc;
  cc.set_cell_id("swivel");
  *cc.mutable_cell()->mutable_bin()->mutable_x_wb() = server::PoseToProto(scene->X_WB);
  for (double v : {0.40, 0.30, 0.20}) cc.mutable_cell()->mutable_bin()->add_inner_size_m(v);
  v1::Cell cell;
  ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());

  // A per-area calibration of the scene's sensor with a smooth warp of up to 2 mm over the bin, stored inactive.
  const Eigen::Vector3d c_W = scene->X_WB.translation();
  v1::SolvePerAreaRequest areas;
  areas.set_parent("cells/swivel");
  areas.set_calibration_id("areas");
  areas.set_areas_x(3);
  areas.set_areas_y(3);
  areas.set_leave_inactive(true);
  int k = 0;
  for (double x = -0.2; x <= 0.2 + 1e-9; x += 0.04) {
    for (double y = -0.15; y <= 0.15 + 1e-9; y += 0.04, ++k) {
      const Eigen::Vector3d p_W = c_W + Eigen::Vector3d(x, y, (k % 2) * 0.06);
      const Eigen::Vector3d warp(0.002 * std::sin(M_PI * (x + 0.2) / 0.4), 0.001 * (y / 0.15),
                                 0.0015 * (x / 0.2) * (x / 0.2));
      *areas.add_pairs() = Pair(scene->X_WS.inverse() * (p_W + warp), p_W);
    }
  }
  v1::Calibration per_area;
  grpc::Status s = c.calibrations().SolvePerArea(c.NewContext().get(), areas, &per_area);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_FALSE(per_area.active());
  absl::StatusOr<SensorToWorldMapping> mapping = server::SensorToWorldMappingFromCalibration(per_area);
  ASSERT_TRUE(mapping.ok()) << mapping.status();

  v1::CreateCalibrationRequest ck;
  ck.set_parent("cells/swivel");
  ck.set_calibration_id("global");
  ck.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
  ck.mutable_calibration()->set_active(true);
  *ck.mutable_calibration()->mutable_x_ws() = per_area.x_ws();
  v1::Calibration rigid;
  ASSERT_TRUE(c.calibrations().CreateCalibration(c.NewContext().get(), ck, &rigid).ok());

  v1::PlanPicksRequest pick;
  pick.set_cell("cells/swivel");
  pick.set_part("parts/l-joint");
  v1::DepthImage* d = pick.mutable_depth_image();
  d->set_data(*EncodeDepthPng16(scene->depth_m, 1e-4));
  d->set_fx_px(scene->camera.fx_px);
  d->set_fy_px(scene->camera.fy_px);
  d->set_cx_px(scene->camera.cx_px);
  d->set_cy_px(scene->camera.cy_px);
  d->set_depth_scale_m(1e-4);
  v1::PlanPicksResponse with_rigid;
  s = c.picks().PlanPicks(c.NewContext().get(), pick, &with_rigid);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_GE(with_rigid.detections_size(), 1);
  EXPECT_EQ(with_rigid.calibration(), "cells/swivel/calibrations/global");

  // Activate the per-area one: now the newer active sensor -> world calibration.
  v1::UpdateCalibrationRequest activate;
  activate.mutable_calibration()->set_name(per_area.name());
  activate.mutable_calibration()->set_active(true);
  activate.mutable_update_mask()->add_paths("active");
  ASSERT_TRUE(c.calibrations().UpdateCalibration(c.NewContext().get(), activate, &per_area).ok());
  v1::PlanPicksResponse with_areas;
  s = c.picks().PlanPicks(c.NewContext().get(), pick, &with_areas);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(with_areas.calibration(), "cells/swivel/calibrations/areas");
  EXPECT_EQ(with_areas.calibration_revision(), per_area.revision());
  ASSERT_GE(with_areas.detections_size(), 1);
  // Instances are matched by position (the search has a time budget, so the lists may differ at the margin).
  int matched = 0;
  double moved_max_mm = 0.0, worst_mm = 0.0, worst_deg = 0.0;
  for (int i = 0; i < with_rigid.detections_size(); ++i) {
    const Eigen::Isometry3d X_WO_rigid = Pose(with_rigid.detections(i).x_wo());
    const Eigen::Isometry3d expected = mapping->MapPose(mapping->X_WS().inverse() * X_WO_rigid);
    for (int j = 0; j < with_areas.detections_size(); ++j) {
      const Eigen::Isometry3d got = Pose(with_areas.detections(j).x_wo());
      if ((got.translation() - expected.translation()).norm() < 5 * kMm) {
        ++matched;
        worst_mm = std::max(worst_mm, (got.translation() - expected.translation()).norm() / kMm);
        worst_deg = std::max(worst_deg, AngleDeg(got.linear(), expected.linear()));
        moved_max_mm = std::max(moved_max_mm, (got.translation() - X_WO_rigid.translation()).norm() / kMm);
        break;
      }
    }
  }
  std::printf("[ figures  ] PlanPicks with per-area: %d of %d instances matched, %.4f mm / %.5f deg from the "
              "per-area pose, moved up to %.2f mm from the rigid one\n",
              matched, with_rigid.detections_size(), worst_mm, worst_deg, moved_max_mm);
  EXPECT_GE(2 * matched, with_rigid.detections_size());
  EXPECT_LT(worst_mm, 0.01);
  EXPECT_LT(worst_deg, 0.001);
  EXPECT_GT(moved_max_mm, 0.3) << "the per-area mapping must differ from the rigid one by the warp";
}

// ---- hand-eye ----

struct HandEyeTruth {
  Eigen::Isometry3d X_WS, X_EP;  // eye-to-hand
  Eigen::Isometry3d X_ES, X_WP;  // eye-in-hand
};

HandEyeTruth Truth() {
  HandEyeTruth t;
  t.X_WS = SensorX_WS();
  t.X_EP = Eigen::Isometry3d::Identity();
  t.X_EP.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  t.X_EP.translation() = Eigen::Vector3d(0.02, -0.03, 0.12);
  t.X_ES = Eigen::Isometry3d::Identity();
  t.X_ES.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  t.X_ES.translation() = Eigen::Vector3d(0.06, 0.01, 0.08);
  t.X_WP = PatternX_WP();
  return t;
}

// 20 robot stations: the flange around a point above the bin (eye-to-hand) or 0.5 m above the pattern
// (eye-in-hand), tilted up to ~30 deg about varied axes and rolled +-60 deg; robot noise 0.1 mm / 1e-4 rad, pattern
// measurement noise 0.05 mm / 2e-4 rad.
v1::SolveHandEyeRequest Stations(v1::HandEyeMode mode, uint32_t seed) {
  const HandEyeTruth t = Truth();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(-0.5, 0.5), roll(-1.05, 1.05), pos(-0.1, 0.1);
  std::normal_distribution<double> robot_t(0, 0.1 * kMm), robot_r(0, 1e-4), sensor_t(0, 0.05 * kMm),
      sensor_r(0, 2e-4);
  auto jitter = [&](Eigen::Isometry3d X, std::normal_distribution<double>& nt, std::normal_distribution<double>& nr) {
    X.translation() += Eigen::Vector3d(nt(rng), nt(rng), nt(rng));
    const Eigen::Vector3d w(nr(rng), nr(rng), nr(rng));
    X.linear() = X.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    return X;
  };
  v1::SolveHandEyeRequest req;
  req.set_parent("cells/bin");
  req.set_calibration_id("hand-eye");
  req.set_mode(mode);
  for (int i = 0; i < 20; ++i) {
    Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
    const Eigen::Matrix3d down = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const double a = tilt(rng), b = tilt(rng), r = roll(rng);
    X_WE.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                    Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()).toRotationMatrix() * down *
                    Eigen::AngleAxisd(r, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d X_SP;
    if (mode == v1::HAND_EYE_MODE_EYE_TO_HAND) {
      X_WE.translation() = Eigen::Vector3d(0.8 + pos(rng), -0.1 + pos(rng), 0.45 + pos(rng));
      X_SP = t.X_WS.inverse() * X_WE * t.X_EP;
    } else {
      X_WE.translation() = t.X_WP * Eigen::Vector3d(0.27, 0.17, 0.0) + Eigen::Vector3d(pos(rng), pos(rng), 0.5);
      X_SP = (X_WE * t.X_ES).inverse() * t.X_WP;
    }
    v1::HandEyeSample* s = req.add_samples();
    *s->mutable_x_we() = server::PoseToProto(jitter(X_WE, robot_t, robot_r));
    *s->mutable_x_sp() = server::PoseToProto(jitter(X_SP, sensor_t, sensor_r));
  }
  return req;
}

TEST_F(CalibrationSolversE2E, HandEyeEyeToHandAndEyeInHandRecoverTheTruth) {
  client::Client c = server_.NewClient();
  const HandEyeTruth t = Truth();
  for (v1::HandEyeMode mode : {v1::HAND_EYE_MODE_EYE_TO_HAND, v1::HAND_EYE_MODE_EYE_IN_HAND}) {
    v1::SolveHandEyeRequest req = Stations(mode, 11);
    req.set_calibration_id(mode == v1::HAND_EYE_MODE_EYE_TO_HAND ? "eye-to-hand" : "eye-in-hand");
    v1::Calibration reply;
    const grpc::Status s = c.calibrations().SolveHandEye(c.NewContext().get(), req, &reply);
    ASSERT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(reply.kind(), v1::CALIBRATION_KIND_HAND_EYE);
    EXPECT_EQ(reply.hand_eye().mode(), mode);
    EXPECT_EQ(reply.hand_eye().method(), "PARK");
    EXPECT_EQ(reply.residuals_mm_size(), 20);
    EXPECT_EQ(reply.hand_eye().residuals_deg_size(), 20);
    EXPECT_EQ(reply.hand_eye().shuffle_trials(), 5);
    double err_mm = 0.0, err_deg = 0.0;
    if (mode == v1::HAND_EYE_MODE_EYE_TO_HAND) {
      ASSERT_TRUE(reply.has_x_ws());
      const Eigen::Isometry3d X_WS = Pose(reply.x_ws());
      err_mm = (X_WS.translation() - t.X_WS.translation()).norm() / kMm;
      err_deg = AngleDeg(X_WS.linear(), t.X_WS.linear());
    } else {
      ASSERT_TRUE(reply.has_x_es());
      const Eigen::Isometry3d X_ES = Pose(reply.x_es());
      err_mm = (X_ES.translation() - t.X_ES.translation()).norm() / kMm;
      err_deg = AngleDeg(X_ES.linear(), t.X_ES.linear());
    }
    std::printf("[ figures  ] hand-eye %s: error %.3f mm / %.4f deg, residual rms %.3f mm / %.4f deg, shuffle "
                "spread %.4f mm / %.5f deg\n",
                mode == v1::HAND_EYE_MODE_EYE_TO_HAND ? "eye-to-hand X_WS" : "eye-in-hand X_ES", err_mm, err_deg,
                reply.rms_mm(), reply.hand_eye().rms_deg(), reply.hand_eye().shuffle_spread_mm(),
                reply.hand_eye().shuffle_spread_deg());
    EXPECT_LT(err_mm, 0.5);
    EXPECT_LT(err_deg, 0.05);
    EXPECT_LT(reply.hand_eye().shuffle_spread_mm(), 0.1);
  }
}

TEST_F(CalibrationSolversE2E, HandEyeThroughTheCliFromACsvOfStations) {
  const v1::SolveHandEyeRequest req = Stations(v1::HAND_EYE_MODE_EYE_TO_HAND, 12);
  const std::string csv = dir_.file("stations.csv");
  {
    std::ofstream out(csv);
    out << "# flange X_WE, pattern X_SP\n"
           "flange_x_mm,flange_y_mm,flange_z_mm,flange_qw,flange_qx,flange_qy,flange_qz,"
           "pattern_x_mm,pattern_y_mm,pattern_z_mm,pattern_qw,pattern_qx,pattern_qy,pattern_qz\n";
    for (const v1::HandEyeSample& s : req.samples()) {
      out << PoseMmWxyz(Pose(s.x_we())) << "," << PoseMmWxyz(Pose(s.x_sp())) << "\n";
    }
  }
  const CliResult r =
      Cli("--json calibrate hand-eye --cell cells/bin --samples " + csv + " --mode eye-to-hand --id he");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json cal = nlohmann::json::parse(r.out);
  EXPECT_EQ(cal["name"], "cells/bin/calibrations/he");
  const auto& p = cal["X_WS"]["position_m"];
  const Eigen::Vector3d p_WS(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  EXPECT_LT((p_WS - SensorX_WS().translation()).norm(), 0.5 * kMm);
  EXPECT_NE(Cli("calibrate hand-eye --cell bin --samples " + csv + " --mode sideways").exit_code, 0);
  {
    std::ofstream bad(dir_.file("short.csv"));
    bad << "1,2,3,1,0,0,0,4,5,6,1,0,0\n";  // 13 numbers: the pattern pose is cut short
  }
  const CliResult short_line =
      Cli("calibrate hand-eye --cell bin --samples " + dir_.file("short.csv") + " --mode eye-in-hand");
  EXPECT_EQ(short_line.exit_code, 2) << short_line.out;
  EXPECT_NE(short_line.out.find("line 1"), std::string::npos) << short_line.out;
}

// ---- the sphere pattern in a cloud ----

TEST_F(CalibrationSolversE2E, PatternInACloudGivesSensorToWorldWithinHalfAMillimetre) {
  client::Client c = server_.NewClient();
  const Eigen::Isometry3d X_WS = SensorX_WS(), X_WP = PatternX_WP();
  const Eigen::Isometry3d X_SP = X_WS.inverse() * X_WP;
  double worst_bin = 0.0, worst_deg = 0.0, worst_origin = 0.0;
  for (uint32_t trial = 0; trial < 3; ++trial) {
    v1::SolveSensorToWorldRequest req;
    req.set_parent("cells/bin");
    req.set_calibration_id("pattern-" + std::to_string(trial));
    const Eigen::Isometry3d taught = TaughtX_WP(X_WP, 700 + trial);
    *req.mutable_x_wp() = server::PoseToProto(taught);
    *req.mutable_pattern_cloud() = PackedMm(PatternCloud_S(X_SP, 0.2 * kMm, 20 + trial));
    v1::Calibration reply;
    const grpc::Status s = c.calibrations().SolveSensorToWorld(c.NewContext().get(), req, &reply);
    ASSERT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(reply.kind(), v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
    EXPECT_EQ(reply.inlier_count(), 6) << "all 6 spheres matched";
    EXPECT_EQ(reply.residuals_mm_size(), 6);
    EXPECT_LT(reply.rms_mm(), 0.2);
    EXPECT_TRUE(reply.has_x_sp());
    const Eigen::Isometry3d solved = Pose(reply.x_ws());
    worst_bin = std::max(worst_bin, BinErrorMm(X_WS, solved));
    worst_deg = std::max(worst_deg, AngleDeg(solved.linear(), X_WS.linear()));
    worst_origin = std::max(worst_origin, (solved.translation() - X_WS.translation()).norm() / kMm);
  }
  std::printf("[ figures  ] pattern in cloud (0.2 mm cloud noise, X_WP from 6 touched centres with 0.1 mm robot noise, 3 trials): worst bin-point error %.3f mm, rotation "
              "%.4f deg, sensor origin %.3f mm\n",
              worst_bin, worst_deg, worst_origin);
  EXPECT_LT(worst_bin, 0.5);
  EXPECT_LT(worst_deg, 0.05);
  EXPECT_LT(worst_origin, 0.5);  // the sensor origin, 1.2 m above the pattern: the rotation error times that lever
}

TEST_F(CalibrationSolversE2E, PatternAndVerifyFromACloudThroughTheCliAlarmOnAMovedSensor) {
  const Eigen::Isometry3d X_WS = SensorX_WS(), X_WP = PatternX_WP();
  const std::string taught = PoseMmWxyz(X_WP);
  WritePlyMm(dir_.file("pattern.ply"), PatternCloud_S(X_WS.inverse() * X_WP, 0.2 * kMm, 5));
  const CliResult solved = Cli("calibrate pattern --cell cells/bin --cloud " + dir_.file("pattern.ply") +
                               " --cloud-units mm --x-wp '" + taught + "' --id pattern");
  ASSERT_EQ(solved.exit_code, 0) << solved.out;
  EXPECT_NE(solved.out.find("6 of 6 spheres matched"), std::string::npos) << solved.out;

  // Same sensor, a new scan: no alarm.
  WritePlyMm(dir_.file("again.ply"), PatternCloud_S(X_WS.inverse() * X_WP, 0.2 * kMm, 6));
  const CliResult same = Cli("--json calibrate verify --cell bin --cloud " + dir_.file("again.ply") +
                             " --cloud-units mm --x-wp '" + taught + "'");
  ASSERT_EQ(same.exit_code, 0) << same.out;
  const nlohmann::json ok = nlohmann::json::parse(same.out);
  EXPECT_EQ(ok["calibration"], "cells/bin/calibrations/pattern");
  EXPECT_LT(ok["max_displacement_mm"].get<double>(), 1.0);

  // The sensor was knocked: turned 0.3 deg about its X axis. Exit 20, as the pairs form.
  Eigen::Isometry3d moved = X_WS;
  moved.linear() = moved.linear() * Eigen::AngleAxisd(0.3 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
  WritePlyMm(dir_.file("moved.ply"), PatternCloud_S(moved.inverse() * X_WP, 0.2 * kMm, 7));
  const CliResult bumped = Cli("calibrate verify --cell bin --cloud " + dir_.file("moved.ply") +
                               " --cloud-units mm --x-wp '" + taught + "'");
  EXPECT_EQ(bumped.exit_code, 20) << bumped.out;
  EXPECT_NE(bumped.out.find("ALARM"), std::string::npos) << bumped.out;

  // The API form reports the deviation in mm and deg.
  client::Client c = server_.NewClient();
  v1::VerifySensorToWorldRequest verify;
  verify.mutable_measurement()->set_parent("cells/bin");
  *verify.mutable_measurement()->mutable_x_wp() = server::PoseToProto(X_WP);
  *verify.mutable_measurement()->mutable_pattern_cloud() = PackedMm(PatternCloud_S(moved.inverse() * X_WP, 0.2 * kMm, 8));
  v1::CalibrationDrift drift;
  ASSERT_TRUE(c.calibrations().VerifySensorToWorld(c.NewContext().get(), verify, &drift).ok());
  std::printf("[ figures  ] verify from cloud, sensor turned 0.3 deg: rotation %.4f deg, max displacement %.3f mm\n",
              drift.rotation_deg(), drift.max_displacement_mm());
  EXPECT_TRUE(drift.alarm());
  EXPECT_NEAR(drift.rotation_deg(), 0.3, 0.05);

  // Bad CLI input: --cloud without --x-wp, a malformed pose.
  EXPECT_EQ(Cli("calibrate verify --cell bin --cloud " + dir_.file("moved.ply")).exit_code, 2);
  EXPECT_EQ(Cli("calibrate pattern --cell bin --cloud " + dir_.file("moved.ply") + " --x-wp '1,2,3'").exit_code, 2);
}

// ---- bad input: clear codes, nothing stored ----

TEST_F(CalibrationSolversE2E, BadInputIsRefusedWithClearMessagesAndNothingIsStored) {
  client::Client c = server_.NewClient();
  const std::string before = DatabaseFingerprint(dir_.file("binpick.db"));
  v1::Calibration out;
  auto per_area = [&](const v1::SolvePerAreaRequest& r) {
    return c.calibrations().SolvePerArea(c.NewContext().get(), r, &out);
  };
  auto hand_eye = [&](const v1::SolveHandEyeRequest& r) {
    return c.calibrations().SolveHandEye(c.NewContext().get(), r, &out);
  };
  auto pattern = [&](const v1::SolveSensorToWorldRequest& r) {
    return c.calibrations().SolveSensorToWorld(c.NewContext().get(), r, &out);
  };
  auto expect = [](const grpc::Status& s, grpc::StatusCode code, const std::string& words) {
    EXPECT_EQ(s.error_code(), code) << s.error_message();
    EXPECT_NE(s.error_message().find(words), std::string::npos) << s.error_message();
  };

  // Per-area: 2 points, collinear points, NaN, a bad grid.
  v1::SolvePerAreaRequest two = PerAreaPairs(SensorX_WS(), 1);
  while (two.pairs_size() > 2) two.mutable_pairs()->RemoveLast();
  expect(per_area(two), grpc::StatusCode::INVALID_ARGUMENT, "3");
  v1::SolvePerAreaRequest collinear = PerAreaPairs(SensorX_WS(), 1);
  for (int i = 0; i < collinear.pairs_size(); ++i) {
    v1::SensorWorldPair* p = collinear.mutable_pairs(i);
    p->set_sensor_y_mm(0);
    p->set_sensor_z_mm(1000);
    p->set_world_y_mm(0);
    p->set_world_z_mm(0);
    p->set_world_x_mm(p->sensor_x_mm());
  }
  expect(per_area(collinear), grpc::StatusCode::INVALID_ARGUMENT, "collinear");
  v1::SolvePerAreaRequest nan = PerAreaPairs(SensorX_WS(), 1);
  nan.mutable_pairs(5)->set_sensor_x_mm(NAN);
  expect(per_area(nan), grpc::StatusCode::INVALID_ARGUMENT, "");
  v1::SolvePerAreaRequest grid = PerAreaPairs(SensorX_WS(), 1);
  grid.set_areas_x(50);
  expect(per_area(grid), grpc::StatusCode::INVALID_ARGUMENT, "areas_x");
  grid = PerAreaPairs(SensorX_WS(), 1);
  grid.add_grid_min_mm(500);
  expect(per_area(grid), grpc::StatusCode::INVALID_ARGUMENT, "grid_min_mm");
  v1::SolvePerAreaRequest no_cell = PerAreaPairs(SensorX_WS(), 1);
  no_cell.set_parent("cells/nope");
  expect(per_area(no_cell), grpc::StatusCode::NOT_FOUND, "cells/nope");

  // Hand-eye: no mode, too few stations, a station without its pattern pose (mismatched), NaN, pure translations.
  v1::SolveHandEyeRequest stations = Stations(v1::HAND_EYE_MODE_EYE_TO_HAND, 3);
  v1::SolveHandEyeRequest r = stations;
  r.set_mode(v1::HAND_EYE_MODE_UNSPECIFIED);
  expect(hand_eye(r), grpc::StatusCode::INVALID_ARGUMENT, "mode");
  r = stations;
  while (r.samples_size() > 2) r.mutable_samples()->RemoveLast();
  expect(hand_eye(r), grpc::StatusCode::INVALID_ARGUMENT, ">= 3 stations");
  r = stations;
  r.mutable_samples(4)->clear_x_sp();
  expect(hand_eye(r), grpc::StatusCode::INVALID_ARGUMENT, "samples[4].X_SP");
  r = stations;
  r.mutable_samples(2)->mutable_x_we()->set_position_m(1, NAN);
  expect(hand_eye(r), grpc::StatusCode::INVALID_ARGUMENT, "samples[2].X_WE");
  r = stations;
  for (int i = 0; i < r.samples_size(); ++i) {
    *r.mutable_samples(i)->mutable_x_we()->mutable_quaternion_wxyz() = stations.samples(0).x_we().quaternion_wxyz();
    *r.mutable_samples(i)->mutable_x_sp()->mutable_quaternion_wxyz() = stations.samples(0).x_sp().quaternion_wxyz();
  }
  expect(hand_eye(r), grpc::StatusCode::INVALID_ARGUMENT, "rotat");

  // Pattern: a cloud of a bare plate (pattern not found), a cloud without X_WP, no unit, both X_SP and a cloud.
  const Eigen::Isometry3d X_SP = SensorX_WS().inverse() * PatternX_WP();
  std::vector<Eigen::Vector3f> plate;
  for (double x = -0.05; x <= 0.59; x += 0.004) {
    for (double y = -0.05; y <= 0.39; y += 0.004) plate.push_back((X_SP * Eigen::Vector3d(x, y, -0.03)).cast<float>());
  }
  v1::SolveSensorToWorldRequest p;
  p.set_parent("cells/bin");
  p.set_calibration_id("pattern");
  *p.mutable_x_wp() = server::PoseToProto(PatternX_WP());
  *p.mutable_pattern_cloud() = PackedMm(plate);
  expect(pattern(p), grpc::StatusCode::INVALID_ARGUMENT, "pattern");
  v1::SolveSensorToWorldRequest q = p;
  *q.mutable_pattern_cloud() = PackedMm(PatternCloud_S(X_SP, 0.2 * kMm, 1));
  q.clear_x_wp();
  expect(pattern(q), grpc::StatusCode::INVALID_ARGUMENT, "X_WP");
  q = p;
  *q.mutable_pattern_cloud() = PackedMm(PatternCloud_S(X_SP, 0.2 * kMm, 1));
  q.mutable_pattern_cloud()->set_unit(v1::LENGTH_UNIT_UNSPECIFIED);
  expect(pattern(q), grpc::StatusCode::INVALID_ARGUMENT, "unit");
  q = p;
  *q.mutable_x_sp() = server::PoseToProto(X_SP);
  expect(pattern(q), grpc::StatusCode::INVALID_ARGUMENT, "one measurement");

  // Verify from a cloud without an active calibration.
  v1::VerifySensorToWorldRequest verify;
  *verify.mutable_measurement() = p;
  *verify.mutable_measurement()->mutable_pattern_cloud() = PackedMm(PatternCloud_S(X_SP, 0.2 * kMm, 1));
  v1::CalibrationDrift drift;
  const grpc::Status v = c.calibrations().VerifySensorToWorld(c.NewContext().get(), verify, &drift);
  expect(v, grpc::StatusCode::FAILED_PRECONDITION, "binpick calibrate");

  EXPECT_EQ(DatabaseFingerprint(dir_.file("binpick.db")), before);
}

}  // namespace
}  // namespace binpick::testing
