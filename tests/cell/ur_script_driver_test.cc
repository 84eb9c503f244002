// The UR driver against a fake controller on loopback that parses the URScript it receives.

#include "clients/cell/ur_script_driver.h"

#include <gtest/gtest.h>

#include "clients/cell/rotation_conventions.h"
#include "tests/cell/fake_robots.h"

namespace binpick::cell {
namespace {

using testing::FakeUrController;


UrScriptDriverOptions Options(int port) {
  UrScriptDriverOptions o;
  o.host = "127.0.0.1";
  o.port = port;
  o.callback_host = "127.0.0.1";
  o.callback_bind = "127.0.0.1";
  o.command_timeout = std::chrono::milliseconds(1500);
  o.gripper_settle_s = 0.05;
  return o;
}

TEST(UrScriptDriver, SendsMovesAsPoseLiteralsTheControllerParsesBackToTheCommandedPoses) {
  FakeUrController robot;
  UrScriptDriver driver(Options(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  const std::vector<Eigen::Isometry3d> targets = {testing::DownPose(0.412, -0.183, 0.1, 0.3), testing::DownPose(0.412, -0.183, 0.02, 0.3),
                                                  testing::DownPose(-0.2, 0.35, 0.25, -2.9)};
  MotionSpeed speed;
  speed.linear_m_per_s = 0.2;
  speed.linear_m_per_s2 = 1.1;
  ASSERT_TRUE(driver.MoveJ(targets[0], speed).ok());
  ASSERT_TRUE(driver.MoveL(targets[1], speed).ok());
  ASSERT_TRUE(driver.Gripper(GripperCommand::kClose).ok());
  ASSERT_TRUE(driver.MoveL(targets[2], speed).ok());
  ASSERT_TRUE(driver.Gripper(GripperCommand::kOpen).ok());
  EXPECT_EQ(driver.Status().commands_done, 5);
  const auto commands = robot.commands();
  ASSERT_EQ(commands.size(), 5u);
  EXPECT_EQ(commands[0].kind, "movej");
  EXPECT_EQ(commands[1].kind, "movel");
  EXPECT_EQ(commands[3].kind, "movel");
  EXPECT_NEAR(commands[1].v, 0.2, 1e-9);
  EXPECT_NEAR(commands[1].a, 1.1, 1e-9);
  EXPECT_NEAR(commands[0].v, speed.joint_rad_per_s, 1e-9);
  int move = 0;
  for (int i : {0, 1, 3}) {
    const auto& p = commands[i].pose;
    ASSERT_EQ(p.size(), 6u);
    const Eigen::Isometry3d& X = targets[move++];
    EXPECT_LT((Eigen::Vector3d(p[0], p[1], p[2]) - X.translation()).norm(), 1e-6);
    const Eigen::Matrix3d R = FromUrRotationVector({p[3], p[4], p[5]});
    EXPECT_LT(Eigen::AngleAxisd(R.transpose() * X.linear()).angle(), 1e-5);
  }
  EXPECT_EQ(commands[2].kind, "set_digital_out");
  EXPECT_EQ(commands[2].output, 0);
  EXPECT_TRUE(commands[2].level);
  EXPECT_FALSE(commands[4].level);
}

TEST(UrScriptDriver, TimesOutWhenTheRobotNeverConfirmsAndRefusesFurtherMoves) {
  FakeUrController robot(FakeUrController::Behaviour::kSilentFrom, 2);
  UrScriptDriver driver(Options(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  ASSERT_TRUE(driver.MoveJ(testing::DownPose(0.4, 0, 0.2, 0), {}).ok());
  const auto t0 = std::chrono::steady_clock::now();
  absl::Status s = driver.MoveL(testing::DownPose(0.4, 0, 0.1, 0), {});
  EXPECT_TRUE(absl::IsDeadlineExceeded(s)) << s;
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(1400));
  EXPECT_TRUE(driver.Status().failed);
  EXPECT_TRUE(absl::IsFailedPrecondition(driver.MoveL(testing::DownPose(0.4, 0, 0.3, 0), {})));
  EXPECT_EQ(robot.programs().size(), 2u);  // nothing was sent after the failure
}

TEST(UrScriptDriver, ReportsADroppedConnectionAsUnavailable) {
  FakeUrController robot(FakeUrController::Behaviour::kDropAt, 2);
  UrScriptDriver driver(Options(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  ASSERT_TRUE(driver.MoveJ(testing::DownPose(0.4, 0, 0.2, 0), {}).ok());
  absl::Status s = driver.MoveL(testing::DownPose(0.4, 0, 0.1, 0), {});
  EXPECT_TRUE(absl::IsUnavailable(s)) << s;
  EXPECT_NE(s.message().find("closed the connection"), std::string::npos) << s;
  EXPECT_FALSE(driver.Status().connected);
}

TEST(UrScriptDriver, ReportsARuntimeExceptionTheControllerStreams) {
  FakeUrController robot(FakeUrController::Behaviour::kRuntimeErrorAt, 1);
  UrScriptDriver driver(Options(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  absl::Status s = driver.MoveL(testing::DownPose(1.4, 0, 0.1, 0), {});  // in the box, out of reach
  EXPECT_TRUE(absl::IsAborted(s)) << s;
  EXPECT_NE(s.message().find("Inverse kinematics failed"), std::string::npos) << s;
  EXPECT_NE(s.message().find("line 2:3"), std::string::npos) << s;
}

TEST(UrScriptDriver, TimedCompletionWaitsTheEstimatedMotionTime) {
  FakeUrController robot;
  UrScriptDriverOptions o = Options(robot.port());
  o.completion = UrScriptDriverOptions::Completion::kTimed;
  o.timed_margin = std::chrono::milliseconds(0);
  UrScriptDriver driver(o);
  ASSERT_TRUE(driver.Connect().ok());
  MotionSpeed speed;
  speed.linear_m_per_s = 0.5;
  speed.linear_m_per_s2 = 5.0;
  ASSERT_TRUE(driver.MoveL(testing::DownPose(0.4, 0, 0.2, 0), speed).ok());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(driver.MoveL(testing::DownPose(0.4, 0.25, 0.2, 0), speed).ok());  // 0.25 m at 0.5 m/s: 0.5 s + v/a = 0.6 s
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(s, 0.55);
  EXPECT_LT(s, 1.5);
  EXPECT_EQ(robot.programs().back().find("socket_open"), std::string::npos);
}

TEST(UrScriptDriver, CannotConnectToANonListeningPort) {
  int port;
  {
    auto l = TcpListener::Listen("127.0.0.1", 0);
    port = (*l)->port();
  }
  UrScriptDriver driver(Options(port));
  EXPECT_TRUE(absl::IsUnavailable(driver.Connect()));
}

}  // namespace
}  // namespace binpick::cell
