// Eye-in-hand PlanPicks against the real binpickd (loopback, temporary SQLite file): a cell whose active calibration
// is a HAND_EYE one solved eye-in-hand (X_ES) maps a scan with X_WS = X_WE * X_ES from the request's flange pose
// x_we; every refusal (no x_we, x_we for a fixed sensor or without a cell, malformed x_we) with its code; an
// eye-to-hand HAND_EYE calibration serves like a SENSOR_TO_WORLD one.

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/str_format.h"

#include "engine/mesh/mesh_import.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/synthetic_bin.h"
#include "clients/cell/proto_convert.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"
#include "tests/e2e/plant_fixture.h"

namespace binpick {
namespace {

namespace v1 = binpick::v1;
using testing::BinpickdProcess;
using testing::DemoPart;
using testing::TempDir;

Eigen::Isometry3d Pose(const v1::Pose& p) { return *cell::IsometryFromProto(p); }

// The sensor on the flange: 60 mm beside the flange axis, 90 mm below the flange face, turned 4 deg about X and
// 30 deg about the optical axis.
Eigen::Isometry3d TrueX_ES() {
  Eigen::Isometry3d X_ES = Eigen::Isometry3d::Identity();
  X_ES.translation() = Eigen::Vector3d(0.06, -0.01, 0.09);
  X_ES.linear() = (Eigen::AngleAxisd(4.0 * M_PI / 180, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  return X_ES;
}

class EyeInHandE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    absl::StatusOr<SyntheticBinScene> scene = testing::DemoBinScene(3, 4);
    ASSERT_TRUE(scene.ok()) << scene.status();
    scene_ = std::move(*scene);
    client::Client c = server_.NewClient();
    ASSERT_TRUE(testing::CreatePlantCatalog(c).ok());
    for (const char* id : {"wrist", "fixed", "eye-to-hand"}) {
      v1::CreateCellRequest cc;
      cc.set_cell_id(id);
      *cc.mutable_cell()->mutable_bin()->mutable_x_wb() = cell::PoseToProto(scene_.X_WB);
      for (double v : {0.40, 0.30, 0.20}) cc.mutable_cell()->mutable_bin()->add_inner_size_m(v);
      cc.mutable_cell()->set_default_part("parts/l-joint");
      v1::Cell cell;
      ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
    }
    // wrist: eye-in-hand X_ES; fixed: SENSOR_TO_WORLD = the scene's X_WS; eye-to-hand: HAND_EYE with X_WS.
    v1::Calibration wrist;
    wrist.set_kind(v1::CALIBRATION_KIND_HAND_EYE);
    wrist.mutable_hand_eye()->set_mode(v1::HAND_EYE_MODE_EYE_IN_HAND);
    *wrist.mutable_x_es() = cell::PoseToProto(TrueX_ES());
    Calibrate("cells/wrist", wrist);
    v1::Calibration fixed;
    fixed.set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
    *fixed.mutable_x_ws() = cell::PoseToProto(scene_.X_WS);
    Calibrate("cells/fixed", fixed);
    v1::Calibration to_hand;
    to_hand.set_kind(v1::CALIBRATION_KIND_HAND_EYE);
    to_hand.mutable_hand_eye()->set_mode(v1::HAND_EYE_MODE_EYE_TO_HAND);
    *to_hand.mutable_x_ws() = cell::PoseToProto(scene_.X_WS);
    Calibrate("cells/eye-to-hand", to_hand);
  }

  void Calibrate(const std::string& cell, v1::Calibration calibration) {
    client::Client c = server_.NewClient();
    v1::CreateCalibrationRequest ck;
    ck.set_parent(cell);
    ck.set_calibration_id("active");
    calibration.set_active(true);
    *ck.mutable_calibration() = std::move(calibration);
    v1::Calibration stored;
    const grpc::Status s = c.calibrations().CreateCalibration(c.NewContext().get(), ck, &stored);
    ASSERT_TRUE(s.ok()) << s.error_message();
  }

  // The scene's depth image for `cell`.
  v1::PlanPicksRequest Request(const std::string& cell) const { return testing::DepthPickRequest(cell, scene_); }

  // The flange pose that puts the sensor where the scene's renderer had it.
  Eigen::Isometry3d X_WE() const { return scene_.X_WS * TrueX_ES().inverse(); }

  grpc::Status Plan(const v1::PlanPicksRequest& request, v1::PlanPicksResponse* reply) {
    client::Client c = server_.NewClient();
    return c.picks().PlanPicks(c.NewContext().get(), request, reply);
  }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
  SyntheticBinScene scene_;
};

// The same scan through the wrist cell (X_WE * X_ES) and the fixed cell (X_WS) finds the same parts at the same
// world poses; the reply says W and gives the X_WS it used.
TEST_F(EyeInHandE2E, WristCameraScanIsMappedWithTheFlangePoseTimesX_ES) {
  v1::PlanPicksRequest wrist = Request("cells/wrist");
  *wrist.mutable_x_we() = cell::PoseToProto(X_WE());
  v1::PlanPicksResponse on_wrist, on_fixed;
  grpc::Status s = Plan(wrist, &on_wrist);
  ASSERT_TRUE(s.ok()) << s.error_message();
  s = Plan(Request("cells/fixed"), &on_fixed);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(on_wrist.frame(), "W");
  EXPECT_EQ(on_wrist.calibration(), "cells/wrist/calibrations/active");
  const Eigen::Isometry3d X_WS_used = Pose(on_wrist.x_ws());
  EXPECT_LT((X_WS_used.translation() - scene_.X_WS.translation()).norm(), 1e-9);
  EXPECT_TRUE(X_WS_used.linear().isApprox(scene_.X_WS.linear(), 1e-9));
  EXPECT_TRUE(Pose(on_fixed.x_ws()).isApprox(scene_.X_WS, 1e-12));
  ASSERT_GE(on_fixed.detections_size(), 1);
  ASSERT_GE(on_wrist.detections_size(), 1);
  // Matched by position (the search has a time budget, so the lists may differ at the margin).
  int matched = 0;
  for (const v1::Detection& f : on_fixed.detections()) {
    for (const v1::Detection& w : on_wrist.detections()) {
      if ((Pose(f.x_wo()).translation() - Pose(w.x_wo()).translation()).norm() < 1e-4) {
        ++matched;
        break;
      }
    }
  }
  EXPECT_GE(2 * matched, on_fixed.detections_size());
  // And the parts are where the renderer put them (the wrist mapping is not merely self-consistent).
  int near_truth = 0;
  for (const v1::Detection& w : on_wrist.detections()) {
    for (const SyntheticInstance& truth : scene_.instances) {
      if ((Pose(w.x_wo()).translation() - truth.X_WO.translation()).norm() < 0.005) ++near_truth;
    }
  }
  EXPECT_GE(near_truth, 1);
}

TEST_F(EyeInHandE2E, WristCellWithoutFlangePoseIsAFailedPreconditionThatSaysWhatIsMissing) {
  v1::PlanPicksResponse reply;
  const grpc::Status s = Plan(Request("cells/wrist"), &reply);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << s.error_message();
  EXPECT_NE(s.error_message().find("eye-in-hand"), std::string::npos) << s.error_message();
  EXPECT_NE(s.error_message().find("send x_we"), std::string::npos) << s.error_message();
}

TEST_F(EyeInHandE2E, FlangePoseForAFixedSensorCellIsInvalidArgument) {
  for (const char* cell : {"cells/fixed", "cells/eye-to-hand"}) {
    v1::PlanPicksRequest request = Request(cell);
    *request.mutable_x_we() = cell::PoseToProto(X_WE());
    v1::PlanPicksResponse reply;
    const grpc::Status s = Plan(request, &reply);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << cell << ": " << s.error_message();
    EXPECT_NE(s.error_message().find("fixed sensor"), std::string::npos) << s.error_message();
  }
  // Without a cell there is no X_ES to combine it with.
  v1::PlanPicksRequest request = Request("");
  request.set_part("parts/l-joint");
  *request.mutable_x_we() = cell::PoseToProto(X_WE());
  v1::PlanPicksResponse reply;
  const grpc::Status s = Plan(request, &reply);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
}

TEST_F(EyeInHandE2E, MalformedFlangePoseIsInvalidArgument) {
  const v1::Pose good = cell::PoseToProto(X_WE());
  std::vector<std::pair<std::string, v1::Pose>> bad;
  v1::Pose nan_position = good;
  nan_position.set_position_m(1, std::numeric_limits<double>::quiet_NaN());
  bad.emplace_back("NaN position", nan_position);
  v1::Pose inf_quaternion = good;
  inf_quaternion.set_quaternion_wxyz(0, std::numeric_limits<double>::infinity());
  bad.emplace_back("Inf quaternion", inf_quaternion);
  v1::Pose long_quaternion = good;
  for (int i = 0; i < 4; ++i) long_quaternion.set_quaternion_wxyz(i, 2 * good.quaternion_wxyz(i));
  bad.emplace_back("quaternion of norm 2", long_quaternion);
  v1::Pose zero_quaternion = good;
  for (int i = 0; i < 4; ++i) zero_quaternion.set_quaternion_wxyz(i, 0.0);
  bad.emplace_back("zero quaternion", zero_quaternion);
  v1::Pose no_rotation = good;
  no_rotation.clear_quaternion_wxyz();
  bad.emplace_back("position only", no_rotation);
  bad.emplace_back("empty pose", v1::Pose());
  for (const auto& [what, pose] : bad) {
    v1::PlanPicksRequest request = Request("cells/wrist");
    *request.mutable_x_we() = pose;
    v1::PlanPicksResponse reply;
    const grpc::Status s = Plan(request, &reply);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << what << ": " << s.error_message();
    EXPECT_NE(s.error_message().find("x_we"), std::string::npos) << what << ": " << s.error_message();
  }
}

// Before eye-in-hand, HAND_EYE calibrations were stored but never used: a cell calibrated eye-to-hand only was
// refused ("no active SENSOR_TO_WORLD").
TEST_F(EyeInHandE2E, EyeToHandHandEyeCalibrationServesLikeASensorToWorldOne) {
  v1::PlanPicksResponse reply;
  const grpc::Status s = Plan(Request("cells/eye-to-hand"), &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(reply.calibration(), "cells/eye-to-hand/calibrations/active");
  EXPECT_EQ(reply.frame(), "W");
  EXPECT_TRUE(Pose(reply.x_ws()).isApprox(scene_.X_WS, 1e-12));
  EXPECT_GE(reply.detections_size(), 1);
}

// `binpick pick --x-we-mm` sends the flange pose: as x,y,z,qw,qx,qy,qz and as a 4x4 matrix the reply's X_WS is
// X_WE * X_ES; without it the wrist cell's refusal comes back as the exit code; a matrix that is not rigid is
// refused by the CLI before anything is sent (exit 2).
TEST_F(EyeInHandE2E, TheCliSendsTheFlangePoseAsAPoseOrA4x4Matrix) {
  const std::string depth = dir_.file("scan.png"), intrinsics = dir_.file("scan.json");
  std::ofstream(depth, std::ios::binary) << *EncodeDepthPng16(scene_.depth_m, 1e-4);
  std::ofstream(intrinsics) << nlohmann::json{{"fx_px", scene_.camera.fx_px}, {"fy_px", scene_.camera.fy_px},
                                              {"cx_px", scene_.camera.cx_px}, {"cy_px", scene_.camera.cy_px},
                                              {"depth_scale_m", 1e-4}}.dump();
  const auto pick = [&](const std::string& x_we_flag) {
    return binpick::testing::RunCommand(std::string(BINPICK_CLI_PATH) + " --server " + server_.address() +
                                        " --token '" + binpick::testing::kAdminToken + "' --json pick --cell wrist" +
                                        " --depth " + depth + " --intrinsics " + intrinsics + x_we_flag);
  };
  const Eigen::Isometry3d X_WE = this->X_WE();
  const Eigen::Vector3d p_mm = 1e3 * X_WE.translation();
  const Eigen::Quaterniond q(X_WE.linear());
  const std::string as_pose =
      absl::StrFormat("%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f", p_mm.x(), p_mm.y(), p_mm.z(), q.w(), q.x(), q.y(), q.z());
  Eigen::Matrix4d m = X_WE.matrix();
  m.topRightCorner<3, 1>() *= 1e3;
  std::string as_matrix;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) as_matrix += absl::StrFormat("%s%.9f", as_matrix.empty() ? "" : ",", m(r, c));
  }
  for (const std::string& x_we : {as_pose, as_matrix}) {
    const binpick::testing::CommandResult r = pick(" --x-we-mm " + x_we);
    ASSERT_EQ(r.exit_code, 0) << r.out;
    const nlohmann::json reply = nlohmann::json::parse(r.out.substr(r.out.find('{')), nullptr, false);
    ASSERT_FALSE(reply.is_discarded()) << r.out;
    EXPECT_EQ(reply.value("frame", ""), "W") << r.out;
    ASSERT_TRUE(reply.contains("X_WS")) << r.out;
    v1::Pose used;
    for (double v : reply["X_WS"]["position_m"]) used.add_position_m(v);
    for (double v : reply["X_WS"]["quaternion_wxyz"]) used.add_quaternion_wxyz(v);
    const Eigen::Isometry3d X_WS_used = Pose(used);
    EXPECT_LT((X_WS_used.translation() - scene_.X_WS.translation()).norm(), 1e-6) << x_we;
    EXPECT_TRUE(X_WS_used.linear().isApprox(scene_.X_WS.linear(), 1e-6)) << x_we;
    EXPECT_GE(reply["detections"].size(), 1u) << r.out;
  }
  const binpick::testing::CommandResult missing = pick("");
  EXPECT_EQ(missing.exit_code, static_cast<int>(grpc::StatusCode::FAILED_PRECONDITION)) << missing.out;
  EXPECT_NE(missing.out.find("x_we"), std::string::npos) << missing.out;
  std::string skewed = as_matrix;
  skewed.replace(0, skewed.find(','), "1.5");  // the rotation block's first entry: no longer a rotation
  for (const std::string& bad : {skewed, std::string("1,2,3,1,0,0,0.5"), std::string("1,2,3,nan,0,0,1"),
                                 std::string("1,2,3")}) {
    const binpick::testing::CommandResult r = pick(" --x-we-mm " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("--x-we-mm"), std::string::npos) << r.out;
  }
}

}  // namespace
}  // namespace binpick
