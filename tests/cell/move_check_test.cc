// The move check every driver runs before sending a move, the reply-pose conversion that feeds it, and the line
// protocol's number formatting: a NaN, a non-unit quaternion, a pose outside the workspace or over the tilt limit is
// never sent, and the drivers refuse it before a byte reaches the (fake) robot.

#include "clients/cell/move_check.h"

#include <cmath>
#include <limits>
#include <thread>

#include <gtest/gtest.h>

#include "clients/cell/pick_motion.h"
#include "clients/cell/proto_convert.h"
#include "clients/cell/simulated_robot.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cell/ur_script_driver.h"
#include "tests/cell/fake_robots.h"

namespace binpick::cell {
namespace {

using testing::DownPose;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

MoveLimits Box() {
  MoveLimits limits;
  limits.min_m = Eigen::Vector3d(0.2, -0.4, 0.0);
  limits.max_m = Eigen::Vector3d(0.8, 0.4, 0.5);
  limits.max_tilt_deg = 30;
  return limits;
}

TEST(CheckMove, AcceptsAPoseInsideTheBoxPointingDown) {
  EXPECT_TRUE(CheckMove(DownPose(0.5, 0.1, 0.2, 1.0), Box()).ok());
  EXPECT_NEAR(ApproachTiltDeg(DownPose(0.5, 0.1, 0.2, 1.0)), 0.0, 1e-9);
}

TEST(CheckMove, RefusesNonFiniteNumbersBadRotationsOutsideTheBoxAndOverTheTilt) {
  Eigen::Isometry3d nan_position = DownPose(0.5, 0.1, 0.2, 0);
  nan_position.translation().x() = kNaN;
  Eigen::Isometry3d inf_rotation = DownPose(0.5, 0.1, 0.2, 0);
  inf_rotation.linear()(0, 0) = std::numeric_limits<double>::infinity();
  Eigen::Isometry3d scaled = DownPose(0.5, 0.1, 0.2, 0);
  scaled.linear() *= 2.0;
  Eigen::Isometry3d mirrored = DownPose(0.5, 0.1, 0.2, 0);
  mirrored.linear().col(0) *= -1.0;
  Eigen::Isometry3d tilted = DownPose(0.5, 0.1, 0.2, 0);
  tilted.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix() * tilted.linear();  // 40 deg
  const std::pair<Eigen::Isometry3d, const char*> cases[] = {
      {nan_position, "non-finite"},       {inf_rotation, "non-finite"},      {scaled, "no proper rotation"},
      {mirrored, "no proper rotation"},   {DownPose(0.9, 0, 0.2, 0), "outside the workspace box"},
      {DownPose(0.5, 0, -0.01, 0), "outside the workspace box"},           {tilted, "over the tilt limit"}};
  for (const auto& [X_WT, expected] : cases) {
    const absl::Status s = CheckMove(X_WT, Box(), "grasp");
    EXPECT_TRUE(absl::IsInvalidArgument(s)) << expected;
    EXPECT_NE(s.message().find(expected), std::string::npos) << s;
    EXPECT_EQ(s.message().rfind("move refused: grasp", 0), 0u) << s;
  }
  EXPECT_NEAR(ApproachTiltDeg(tilted), 0.7 * 180 / M_PI, 1e-9);
}

TEST(CheckMove, LimitsThemselvesAreChecked) {
  MoveLimits limits = Box();
  EXPECT_TRUE(CheckMoveLimits(limits).ok());
  limits.max_m.x() = limits.min_m.x();
  EXPECT_FALSE(CheckMoveLimits(limits).ok());
  limits = Box();
  limits.max_tilt_deg = 0;
  EXPECT_FALSE(CheckMoveLimits(limits).ok());
  limits.max_tilt_deg = kNaN;
  EXPECT_FALSE(CheckMoveLimits(limits).ok());
}

// The retreat (straight up) and the pre-grasp (backed off along -Z_T) are checked too, not only the grasp.
TEST(CheckPickMotion, RefusesAGraspWhosePreGraspOrRetreatLeavesTheBox) {
  CellLoopOptions options;
  options.workspace = Box();
  options.X_W_place = DownPose(0.3, 0.3, 0.1, 0);
  options.pre_grasp_offset_m = 0.08;
  options.retreat_height_m = 0.10;
  EXPECT_TRUE(CheckPickMotion(DownPose(0.5, 0, 0.2, 0), options).ok());
  const absl::Status pre = CheckPickMotion(DownPose(0.5, 0, 0.45, 0), options);  // pre-grasp 0.53 m: over max z
  EXPECT_NE(pre.message().find("move refused: pre-grasp"), std::string::npos) << pre;
  options.pre_grasp_offset_m = 0.01;
  const absl::Status up = CheckPickMotion(DownPose(0.5, 0, 0.45, 0), options);
  EXPECT_NE(up.message().find("move refused: retreat"), std::string::npos) << up;
  options.X_W_place = DownPose(0.3, 0.3, 0.45, 0);
  const absl::Status place = CheckPickMotion(DownPose(0.5, 0, 0.2, 0), options);
  EXPECT_NE(place.message().find("move refused: above place"), std::string::npos) << place;
}

TEST(IsometryFromProto, RefusesAMissingPositionAZeroOrNonUnitQuaternionAndNaN) {
  binpick::v1::Pose pose;
  pose.add_quaternion_wxyz(0), pose.add_quaternion_wxyz(1), pose.add_quaternion_wxyz(0), pose.add_quaternion_wxyz(0);
  EXPECT_TRUE(absl::IsInvalidArgument(IsometryFromProto(pose).status()));  // no position: not (0, 0, 0)
  for (double p : {0.4, 0.1, 0.2}) pose.add_position_m(p);
  absl::StatusOr<Eigen::Isometry3d> ok = IsometryFromProto(pose);
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_TRUE(ok->isApprox(DownPose(0.4, 0.1, 0.2, 0), 1e-12));
  binpick::v1::Pose zero = pose;
  for (int i = 0; i < 4; ++i) zero.set_quaternion_wxyz(i, 0);
  EXPECT_NE(IsometryFromProto(zero).status().message().find("norm 0"), std::string::npos);  // not the identity
  binpick::v1::Pose no_rotation = pose;
  no_rotation.clear_quaternion_wxyz();
  EXPECT_TRUE(absl::IsInvalidArgument(IsometryFromProto(no_rotation).status()));
  binpick::v1::Pose half = pose;
  half.set_quaternion_wxyz(1, 0.5);
  EXPECT_TRUE(absl::IsInvalidArgument(IsometryFromProto(half).status()));
  binpick::v1::Pose nan = pose;
  nan.set_position_m(2, kNaN);
  EXPECT_TRUE(absl::IsInvalidArgument(IsometryFromProto(nan).status()));
}

TEST(FormatFrame, NeverPrintsNanOrInfinityAndNeverCutsANumber) {
  const absl::StatusOr<std::string> nan = TcpLineDriver::FormatFrame("{x_mm:.2f}\n", {{"x_mm", kNaN}}, {});
  EXPECT_TRUE(absl::IsInvalidArgument(nan.status())) << nan.value_or("");
  EXPECT_NE(nan.status().message().find("{x_mm}"), std::string::npos) << nan.status();
  const absl::StatusOr<std::string> inf =
      TcpLineDriver::FormatFrame("{z_mm:.0f}\n", {{"z_mm", -std::numeric_limits<double>::infinity()}}, {});
  EXPECT_TRUE(absl::IsInvalidArgument(inf.status())) << inf.value_or("");
  // 1e70 with 2 decimals is 73 characters: an error, not its first 63.
  const absl::StatusOr<std::string> long_number = TcpLineDriver::FormatFrame("{x_mm:.2f}\n", {{"x_mm", 1e70}}, {});
  EXPECT_TRUE(absl::IsInvalidArgument(long_number.status())) << long_number.value_or("");
  const absl::StatusOr<std::string> wide = TcpLineDriver::FormatFrame("{x_mm:80.1f}\n", {{"x_mm", 1.0}}, {});
  EXPECT_TRUE(absl::IsInvalidArgument(wide.status())) << wide.value_or("");
  EXPECT_EQ(TcpLineDriver::FormatFrame("{x_mm:.2f}\n", {{"x_mm", 412.345}}, {}).value_or(""), "412.35\n");
}

// The fake robots record every frame they get: a refused move never reaches them, and the driver stays usable.
TEST(DriversRefuseMoves, TcpLineSendsNoFrameForANanOrOutOfWorkspacePose) {
  testing::FakeLineRobot fake;
  TcpLineDriverOptions o;
  o.port = fake.port();
  o.workspace = Box();
  TcpLineDriver robot(o);
  ASSERT_TRUE(robot.Connect().ok());
  Eigen::Isometry3d nan = DownPose(0.5, 0, 0.2, 0);
  nan.translation().y() = kNaN;
  EXPECT_TRUE(absl::IsInvalidArgument(robot.MoveL(nan, {})));
  EXPECT_TRUE(absl::IsInvalidArgument(robot.MoveJ(DownPose(1.2, 0, 0.2, 0), {})));
  ASSERT_TRUE(robot.MoveL(DownPose(0.5, 0, 0.2, 0), {}).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto frames = fake.frames();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0][0], "500.00");
}

TEST(DriversRefuseMoves, UrSendsNoProgramForANanOrOutOfWorkspacePose) {
  testing::FakeUrController fake;
  UrScriptDriverOptions o;
  o.port = fake.port();
  o.callback_bind = "127.0.0.1";
  o.command_timeout = std::chrono::milliseconds(1500);
  o.workspace = Box();
  UrScriptDriver robot(o);
  ASSERT_TRUE(robot.Connect().ok());
  Eigen::Isometry3d nan = DownPose(0.5, 0, 0.2, 0);
  nan.linear()(2, 2) = kNaN;
  EXPECT_TRUE(absl::IsInvalidArgument(robot.MoveJ(nan, {})));
  EXPECT_TRUE(absl::IsInvalidArgument(robot.MoveL(DownPose(0.5, 0, 0.7, 0), {})));
  ASSERT_TRUE(robot.MoveL(DownPose(0.5, 0, 0.2, 0), {}).ok());
  EXPECT_EQ(fake.commands().size(), 1u);
}

TEST(DriversRefuseMoves, SimulatedRobotRecordsNoRefusedMove) {
  SimulatedRobotOptions o;
  o.workspace = Box();
  SimulatedRobot robot(o);
  ASSERT_TRUE(robot.Connect().ok());
  EXPECT_TRUE(absl::IsInvalidArgument(robot.MoveL(DownPose(0.5, 0, 0.6, 0), {})));
  EXPECT_TRUE(robot.commands().empty());
}

}  // namespace
}  // namespace binpick::cell
