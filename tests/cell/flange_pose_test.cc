// The flange pose at capture (eye-in-hand): the TCP line protocol's "POSE?" query against a fake robot on loopback
// and its strict reply parser (line_pose_reply.h), the UR driver reading the Cartesian info the controller streams,
// and the simulated robot's exact pose.

#include "clients/cell/line_pose_reply.h"

#include <gtest/gtest.h>

#include "clients/cell/simulated_robot.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cell/ur_script_driver.h"
#include "tests/cell/fake_robots.h"

namespace binpick::cell {
namespace {

using testing::FakeLineRobot;

TEST(LinePoseReply, ParsesMillimetresAndTheConventionsAngles) {
  absl::StatusOr<Eigen::Isometry3d> X_WE =
      ParseLinePoseReply("POSE 400.5,-100.25,650,180.0,0.0,90.0\r", "POSE", RotationConvention::kMitsubishiAbc);
  ASSERT_TRUE(X_WE.ok()) << X_WE.status();
  EXPECT_TRUE(X_WE->translation().isApprox(Eigen::Vector3d(0.4005, -0.10025, 0.65), 1e-12));
  EXPECT_TRUE(X_WE->linear().isApprox(FromMitsubishiAbc({180.0, 0.0, 90.0}), 1e-12));
  absl::StatusOr<Eigen::Isometry3d> abb =
      ParseLinePoseReply("POSE 1,2,3,0,1,0,0", "POSE", RotationConvention::kAbbQuaternion);
  ASSERT_TRUE(abb.ok()) << abb.status();
  EXPECT_TRUE(abb->linear().isApprox(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(), 1e-12));
  absl::StatusOr<Eigen::Isometry3d> ur =
      ParseLinePoseReply("POSE 1e2,-2.5E1,+3.,0,0,1.5707963267948966", "POSE", RotationConvention::kUrRotationVector);
  ASSERT_TRUE(ur.ok()) << ur.status();
  EXPECT_TRUE(ur->translation().isApprox(Eigen::Vector3d(0.1, -0.025, 0.003), 1e-12));
}

// Every bad reply is refused with a reason: never a pose made of NaN, a default or half a number.
TEST(LinePoseReply, RefusesEveryMalformedReply) {
  const std::vector<std::pair<std::string, RotationConvention>> bad = {
      {"", RotationConvention::kMitsubishiAbc},
      {"OK", RotationConvention::kMitsubishiAbc},
      {"POSE", RotationConvention::kMitsubishiAbc},
      {"POSE400,0,0,0,0,0", RotationConvention::kMitsubishiAbc},          // no space after the prefix
      {"POSX 400,0,0,0,0,0", RotationConvention::kMitsubishiAbc},
      {"POSE 400,0,0,0,0", RotationConvention::kMitsubishiAbc},           // 5 fields
      {"POSE 400,0,0,0,0,0,0", RotationConvention::kMitsubishiAbc},       // 7 fields
      {"POSE 400,0,0,0,0,0", RotationConvention::kAbbQuaternion},         // abb needs 7
      {"POSE 400,,0,0,0,0", RotationConvention::kMitsubishiAbc},          // empty field
      {"POSE nan,0,0,0,0,0", RotationConvention::kMitsubishiAbc},
      {"POSE 0,inf,0,0,0,0", RotationConvention::kMitsubishiAbc},
      {"POSE 0,0,0x10,0,0,0", RotationConvention::kMitsubishiAbc},        // hex
      {"POSE 0,0,1e400,0,0,0", RotationConvention::kMitsubishiAbc},       // overflows to inf
      {"POSE 0,0,200000,0,0,0", RotationConvention::kMitsubishiAbc},      // 200 m
      {"POSE 0,0,0,0,0,1000", RotationConvention::kMitsubishiAbc},        // beyond two turns
      {"POSE 0,0,0,0,0,20", RotationConvention::kUrRotationVector},       // 20 rad
      {"POSE 0,0, 5,0,0,0", RotationConvention::kMitsubishiAbc},          // space inside
      {"POSE 0,0,5mm,0,0,0", RotationConvention::kMitsubishiAbc},         // trailing text in a field
      {"POSE 0,0,5,0,0,0,", RotationConvention::kMitsubishiAbc},          // trailing comma
      {"POSE 0,0,5,.,0,0", RotationConvention::kMitsubishiAbc},
      {"POSE 0,0,5,1e,0,0", RotationConvention::kMitsubishiAbc},
      {"POSE 1,2,3,0,0,0,0", RotationConvention::kAbbQuaternion},         // zero quaternion
      {"POSE 1,2,3,1,1,0,0", RotationConvention::kAbbQuaternion},         // norm sqrt 2
  };
  for (const auto& [line, convention] : bad) {
    absl::StatusOr<Eigen::Isometry3d> X_WE = ParseLinePoseReply(line, "POSE", convention);
    EXPECT_TRUE(absl::IsInvalidArgument(X_WE.status())) << "'" << line << "' gave " << X_WE.status();
  }
}

TEST(TcpLineDriver, PoseQueryReturnsTheRobotsFlangePose) {
  FakeLineRobot robot;
  robot.SetPoseReply("POSE 412.50,-183.90,640.00,180.00,0.00,7.70");
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  absl::StatusOr<Eigen::Isometry3d> X_WE = driver.FlangePoseAtCapture();
  ASSERT_TRUE(X_WE.ok()) << X_WE.status();
  EXPECT_TRUE(X_WE->translation().isApprox(Eigen::Vector3d(0.4125, -0.1839, 0.64), 1e-12));
  EXPECT_TRUE(X_WE->linear().isApprox(FromMitsubishiAbc({180.0, 0.0, 7.7}), 1e-12));
  ASSERT_EQ(robot.frames().size(), 1u);
  EXPECT_EQ(robot.frames()[0], std::vector<std::string>{"POSE?"});
  EXPECT_FALSE(driver.Status().failed);
}

// A garbled pose fails the driver (Aborted, no further command): a scan mapped with it could send the robot astray.
TEST(TcpLineDriver, AMalformedPoseReplyFailsTheDriver) {
  FakeLineRobot robot;
  robot.SetPoseReply("POSE 412.50,nan,640.00,180.00,0.00,7.70");
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  absl::StatusOr<Eigen::Isometry3d> X_WE = driver.FlangePoseAtCapture();
  EXPECT_TRUE(absl::IsAborted(X_WE.status())) << X_WE.status();
  EXPECT_NE(X_WE.status().message().find("not a plain number"), std::string::npos) << X_WE.status();
  EXPECT_TRUE(driver.Status().failed);
  EXPECT_TRUE(absl::IsFailedPrecondition(driver.MoveL(testing::DownPose(0.4, 0, 0.3, 0), {})));
  EXPECT_EQ(robot.frames().size(), 1u) << "nothing sent after the bad pose";
}

TEST(TcpLineDriver, ARobotRefusingThePoseQueryIsAborted) {
  FakeLineRobot robot;  // answers "ERR no pose"
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  absl::StatusOr<Eigen::Isometry3d> X_WE = driver.FlangePoseAtCapture();
  EXPECT_TRUE(absl::IsAborted(X_WE.status())) << X_WE.status();
  EXPECT_NE(X_WE.status().message().find("no pose"), std::string::npos) << X_WE.status();
}

TEST(TcpLineDriver, ASilentRobotTimesOutOnThePoseQuery) {
  FakeLineRobot robot(FakeLineRobot::Behaviour::kSilentAt, 1);
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  EXPECT_TRUE(absl::IsDeadlineExceeded(driver.FlangePoseAtCapture().status()));
}

UrScriptDriverOptions UrOptions(int port) {
  UrScriptDriverOptions o;
  o.port = port;
  o.completion = UrScriptDriverOptions::Completion::kTimed;
  o.timed_margin = std::chrono::milliseconds(0);
  return o;
}

// The UR controller streams the actual TCP pose and the TCP offset; the flange is X_WT * X_ET^-1.
TEST(UrScriptDriver, FlangePoseComesFromTheStreamedCartesianInfo) {
  testing::FakeUrController controller;
  const Eigen::Isometry3d X_WT = testing::DownPose(0.41, -0.12, 0.33, 0.4);
  Eigen::Isometry3d X_ET = Eigen::Isometry3d::Identity();
  X_ET.translation() = Eigen::Vector3d(0.0, 0.01, 0.18);
  X_ET.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  controller.StreamCartesianInfo(X_WT, X_ET);
  UrScriptDriver driver(UrOptions(controller.port()));
  ASSERT_TRUE(driver.Connect().ok());
  absl::StatusOr<Eigen::Isometry3d> X_WE = driver.FlangePoseAtCapture();
  ASSERT_TRUE(X_WE.ok()) << X_WE.status();
  EXPECT_TRUE((*X_WE * X_ET).isApprox(X_WT, 1e-9));
  EXPECT_FALSE(driver.Status().failed);
}

// A NaN in the streamed pose is not a pose: no fresh Cartesian info arrives, so the query fails (and the driver).
TEST(UrScriptDriver, AStreamedPoseWithNaNIsNeverUsed) {
  for (int nan_at : {1, 4, 8}) {
    testing::FakeUrController controller;
    controller.StreamCartesianInfo(testing::DownPose(0.4, 0, 0.3, 0), Eigen::Isometry3d::Identity(), nan_at);
    UrScriptDriver driver(UrOptions(controller.port()));
    ASSERT_TRUE(driver.Connect().ok());
    absl::StatusOr<Eigen::Isometry3d> X_WE = driver.FlangePoseAtCapture();
    EXPECT_TRUE(absl::IsDeadlineExceeded(X_WE.status())) << nan_at << ": " << X_WE.status();
    EXPECT_TRUE(driver.Status().failed);
  }
}

// The simulated robot knows its flange exactly: X_WE = X_WT * X_ET^-1 of the last target.
TEST(SimulatedRobot, FlangePoseIsTheLastTargetTimesTheInverseTcpOffset) {
  SimulatedRobotOptions options;
  options.X_ET.translation() = Eigen::Vector3d(0, 0, 0.15);
  SimulatedRobot robot(options);
  EXPECT_TRUE(absl::IsFailedPrecondition(robot.FlangePoseAtCapture().status())) << "not connected";
  ASSERT_TRUE(robot.Connect().ok());
  const Eigen::Isometry3d X_WT = testing::DownPose(0.4, -0.1, 0.3, 0.2);
  ASSERT_TRUE(robot.MoveJ(X_WT, {}).ok());
  absl::StatusOr<Eigen::Isometry3d> X_WE = robot.FlangePoseAtCapture();
  ASSERT_TRUE(X_WE.ok()) << X_WE.status();
  EXPECT_TRUE((*X_WE * options.X_ET).isApprox(X_WT, 1e-12));
  EXPECT_NEAR(X_WE->translation().z(), 0.45, 1e-12);  // the flange 150 mm above a TCP pointing down
}

}  // namespace
}  // namespace binpick::cell
