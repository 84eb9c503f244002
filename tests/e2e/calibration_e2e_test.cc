// Sensor -> world calibration through the real binpickd: point pairs with noise and an outlier, the drift check,
// and degenerate input (nothing stored).

#include <random>

#include <gtest/gtest.h>

#include "server/proto_convert.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

class CalibrationE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    client::Client c = server_.NewClient();
    v1::CreateCellRequest cc;
    cc.set_cell_id("bin");
    for (double v : {0.6, 0.4, 0.3}) cc.mutable_cell()->mutable_bin()->add_inner_size_m(v);
    *cc.mutable_cell()->mutable_bin()->mutable_x_wb() = server::PoseToProto(Eigen::Isometry3d(Eigen::Translation3d(0.6, 0, 0)));
    v1::Cell cell;
    ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
    X_WS_.translation() = Eigen::Vector3d(0.62, -0.03, 1.15);
    X_WS_.linear() = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                      Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  }

  // 12 pattern points over the bin seen by a sensor at X_WS (0.2 mm noise) and touched by the robot (0.1 mm).
  v1::SolveSensorToWorldRequest Pairs(const Eigen::Isometry3d& X_WS, bool outlier, uint32_t seed) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> sensor(0, 0.0002), robot(0, 0.0001);
    v1::SolveSensorToWorldRequest req;
    req.set_parent("cells/bin");
    req.set_calibration_id("s2w");
    for (int i = 0; i < 12; ++i) {
      const int row = i / 6;  // two rows of six stations
      const Eigen::Vector3d p_W(0.35 + 0.1 * (i % 6), -0.15 + 0.3 * row, 0.02 + 0.05 * (i % 3));
      const Eigen::Vector3d p_S =
          X_WS.inverse() * p_W + Eigen::Vector3d(sensor(rng), sensor(rng), sensor(rng)) +
          (outlier && i == 7 ? Eigen::Vector3d(0.012, 0, 0) : Eigen::Vector3d::Zero());
      const Eigen::Vector3d q_W = p_W + Eigen::Vector3d(robot(rng), robot(rng), robot(rng));
      v1::SensorWorldPair* p = req.add_pairs();
      p->set_sensor_x_mm(1e3 * p_S.x());
      p->set_sensor_y_mm(1e3 * p_S.y());
      p->set_sensor_z_mm(1e3 * p_S.z());
      p->set_world_x_mm(1e3 * q_W.x());
      p->set_world_y_mm(1e3 * q_W.y());
      p->set_world_z_mm(1e3 * q_W.z());
    }
    return req;
  }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
  Eigen::Isometry3d X_WS_ = Eigen::Isometry3d::Identity();
};

TEST_F(CalibrationE2E, SolvesSensorToWorldRejectsTheOutlierAndStoresIt) {
  client::Client c = server_.NewClient();
  v1::Calibration calibration;
  const grpc::Status s =
      c.calibrations().SolveSensorToWorld(c.NewContext().get(), Pairs(X_WS_, /*outlier=*/true, 1), &calibration);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(calibration.name(), "cells/bin/calibrations/s2w");
  EXPECT_TRUE(calibration.active());
  EXPECT_EQ(calibration.inlier_count(), 11) << "the 12 mm outlier is rejected";
  EXPECT_GT(calibration.residuals_mm(7), 5.0);
  EXPECT_LT(calibration.rms_mm(), 0.5);
  const Eigen::Isometry3d X_WS = *server::PoseFromProto(calibration.x_ws(), "X_WS");
  // Over the bin, the solved and true transforms agree within 0.5 mm; rotation within 0.05 deg.
  for (const Eigen::Vector3d& p_W : {Eigen::Vector3d(0.3, -0.2, 0.0), Eigen::Vector3d(0.9, 0.2, 0.3)}) {
    const Eigen::Vector3d p_S = X_WS_.inverse() * p_W;
    EXPECT_LT(1e3 * (X_WS * p_S - p_W).norm(), 0.5);
  }
  EXPECT_LT(Eigen::AngleAxisd(X_WS.rotation().transpose() * X_WS_.rotation()).angle() * 180 / M_PI, 0.05);
}

TEST_F(CalibrationE2E, VerifyReportsDriftAndAlarmsWhenTheSensorMoved) {
  client::Client c = server_.NewClient();
  v1::Calibration calibration;
  ASSERT_TRUE(c.calibrations().SolveSensorToWorld(c.NewContext().get(), Pairs(X_WS_, false, 2), &calibration).ok());
  v1::VerifySensorToWorldRequest same;
  *same.mutable_measurement() = Pairs(X_WS_, false, 3);
  v1::CalibrationDrift drift;
  ASSERT_TRUE(c.calibrations().VerifySensorToWorld(c.NewContext().get(), same, &drift).ok());
  EXPECT_FALSE(drift.alarm());
  EXPECT_LT(drift.max_displacement_mm(), 1.0);
  Eigen::Isometry3d moved = X_WS_;
  moved.linear() = moved.linear() * Eigen::AngleAxisd(0.005, Eigen::Vector3d::UnitY()).toRotationMatrix();  // 0.29 deg
  v1::VerifySensorToWorldRequest bumped;
  *bumped.mutable_measurement() = Pairs(moved, false, 4);
  ASSERT_TRUE(c.calibrations().VerifySensorToWorld(c.NewContext().get(), bumped, &drift).ok());
  EXPECT_TRUE(drift.alarm());
  EXPECT_GT(drift.max_displacement_mm(), 3.0);
  EXPECT_EQ(drift.calibration(), "cells/bin/calibrations/s2w");
}

TEST_F(CalibrationE2E, DegeneratePointSetsAreRefusedAndNothingIsStored) {
  client::Client c = server_.NewClient();
  const std::string before = DatabaseFingerprint(dir_.file("binpick.db"));
  v1::Calibration out;
  v1::SolveSensorToWorldRequest two = Pairs(X_WS_, false, 5);
  while (two.pairs_size() > 2) two.mutable_pairs()->RemoveLast();
  EXPECT_EQ(c.calibrations().SolveSensorToWorld(c.NewContext().get(), two, &out).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::SolveSensorToWorldRequest collinear = Pairs(X_WS_, false, 6);
  for (int i = 0; i < collinear.pairs_size(); ++i) {
    v1::SensorWorldPair* p = collinear.mutable_pairs(i);
    p->set_sensor_y_mm(0);
    p->set_sensor_z_mm(1000);
    p->set_world_y_mm(0);
    p->set_world_z_mm(0);
    p->set_world_x_mm(p->sensor_x_mm());
  }
  EXPECT_EQ(c.calibrations().SolveSensorToWorld(c.NewContext().get(), collinear, &out).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::SolveSensorToWorldRequest nan = Pairs(X_WS_, false, 7);
  nan.mutable_pairs(3)->set_world_z_mm(NAN);
  EXPECT_EQ(c.calibrations().SolveSensorToWorld(c.NewContext().get(), nan, &out).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::VerifySensorToWorldRequest no_active;
  *no_active.mutable_measurement() = Pairs(X_WS_, false, 8);
  v1::CalibrationDrift drift;
  EXPECT_EQ(c.calibrations().VerifySensorToWorld(c.NewContext().get(), no_active, &drift).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(DatabaseFingerprint(dir_.file("binpick.db")), before);
}

}  // namespace
}  // namespace binpick::testing
