// The TCP-line driver against a fake robot on loopback that parses the text frames it receives.

#include "clients/cell/tcp_line_driver.h"

#include <gtest/gtest.h>

#include "tests/cell/fake_robots.h"

namespace binpick::cell {
namespace {

using testing::FakeLineRobot;


TEST(TcpLineDriver, SendsMitsubishiFramesInMillimetresAndDegreesThatParseBackToThePose) {
  FakeLineRobot robot;
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  const Eigen::Isometry3d X_WT = testing::DownPose(0.4138, -0.1839, 0.02, 7.7 * M_PI / 180.0);
  ASSERT_TRUE(driver.MoveL(X_WT, {}).ok());
  ASSERT_TRUE(driver.Gripper(GripperCommand::kClose).ok());
  const auto frames = robot.frames();
  ASSERT_EQ(frames.size(), 2u);
  ASSERT_EQ(frames[0].size(), 6u);
  EXPECT_NEAR(std::stod(frames[0][0]), 413.80, 0.006);
  EXPECT_NEAR(std::stod(frames[0][1]), -183.90, 0.006);
  EXPECT_NEAR(std::stod(frames[0][2]), 20.00, 0.006);
  const MitsubishiAbc abc{std::stod(frames[0][3]), std::stod(frames[0][4]), std::stod(frames[0][5])};
  EXPECT_LT(Eigen::AngleAxisd(FromMitsubishiAbc(abc).transpose() * X_WT.linear()).angle(), 0.01 * M_PI / 180 * 2);
  EXPECT_NEAR(abc.c_deg, 7.7, 0.006);  // the wrist turn is C (about Z) for Mitsubishi
  EXPECT_EQ(frames[1], (std::vector<std::string>{"GRIP", "CLOSE"}));
}

TEST(TcpLineDriver, FillsCustomTemplatesForOtherConventionsAndSpeeds) {
  FakeLineRobot robot(FakeLineRobot::Behaviour::kOk, 0, /*hold_reply=*/true);
  TcpLineDriverOptions o = testing::LineDriverOptions(robot.port());
  o.convention = RotationConvention::kKukaAbc;
  o.move_l_frame = "LIN,{seq:d},{x_mm:.1f},{y_mm:.1f},{z_mm:.1f},{a_deg:.3f},{b_deg:.3f},{c_deg:.3f},{speed_mm_s:.0f}\n";
  TcpLineDriver driver(o);
  ASSERT_TRUE(driver.Connect().ok());
  MotionSpeed speed;
  speed.linear_m_per_s = 0.125;
  const Eigen::Isometry3d X_WT = testing::DownPose(-0.1, 0.5, 0.3, -1.0);
  ASSERT_TRUE(driver.MoveL(X_WT, speed).ok());
  ASSERT_TRUE(driver.Gripper(GripperCommand::kClose).ok());
  EXPECT_EQ(driver.Status().hold, HoldState::kHolding);
  const auto f = robot.frames();
  ASSERT_EQ(f[0].size(), 9u);
  EXPECT_EQ(f[0][0], "LIN");
  EXPECT_EQ(f[0][1], "1");
  EXPECT_EQ(f[0][2], "-100.0");
  EXPECT_EQ(f[0][8], "125");
  const KukaAbc abc{std::stod(f[0][5]), std::stod(f[0][6]), std::stod(f[0][7])};
  EXPECT_LT(Eigen::AngleAxisd(FromKukaAbc(abc).transpose() * X_WT.linear()).angle(), 1e-4);
}

TEST(TcpLineDriver, RejectsUnknownTemplateFieldsBeforeConnecting) {
  TcpLineDriverOptions o = testing::LineDriverOptions(1);
  o.move_l_frame = "{x_mm},{rx}\n";  // rx is a UR field, not Mitsubishi
  TcpLineDriver driver(o);
  absl::Status s = driver.Connect();
  EXPECT_TRUE(absl::IsInvalidArgument(s)) << s;
  EXPECT_NE(s.message().find("{rx}"), std::string::npos);
}

TEST(TcpLineDriver, AnErrorAnswerFailsTheCommandWithTheRobotsText) {
  FakeLineRobot robot(FakeLineRobot::Behaviour::kErrorAt, 2);
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  ASSERT_TRUE(driver.MoveJ(testing::DownPose(0.4, 0, 0.2, 0), {}).ok());
  absl::Status s = driver.MoveL(testing::DownPose(1.4, 0, 0.2, 0), {});
  EXPECT_TRUE(absl::IsAborted(s)) << s;
  EXPECT_NE(s.message().find("position out of reach"), std::string::npos) << s;
  EXPECT_TRUE(absl::IsFailedPrecondition(driver.Gripper(GripperCommand::kOpen)));
  EXPECT_EQ(robot.frames().size(), 2u);  // nothing sent after the error
}

TEST(TcpLineDriver, TimesOutWithoutAnAnswer) {
  FakeLineRobot robot(FakeLineRobot::Behaviour::kSilentAt, 1);
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  const auto t0 = std::chrono::steady_clock::now();
  absl::Status s = driver.MoveL(testing::DownPose(0.4, 0, 0.2, 0), {});
  EXPECT_TRUE(absl::IsDeadlineExceeded(s)) << s;
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(750));
  EXPECT_TRUE(driver.Status().failed);
}

TEST(TcpLineDriver, ADroppedConnectionIsUnavailable) {
  FakeLineRobot robot(FakeLineRobot::Behaviour::kDropAt, 1);
  TcpLineDriver driver(testing::LineDriverOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  absl::Status s = driver.MoveL(testing::DownPose(0.4, 0, 0.2, 0), {});
  EXPECT_TRUE(absl::IsUnavailable(s)) << s;
  EXPECT_FALSE(driver.Status().connected);
}

TEST(TcpLineDriver, FormatFrameHandlesBracesAndFormats) {
  auto s = TcpLineDriver::FormatFrame("{{X}}={x:.3f};{n:d};{w}", {{"x", 1.23456}, {"n", 41.6}}, {{"w", "ON"}});
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(*s, "{X}=1.235;42;ON");
  EXPECT_EQ(*TcpLineDriver::FormatFrame("{x:.2f}", {{"x", -0.001}}, {}), "0.00");
  EXPECT_FALSE(TcpLineDriver::FormatFrame("{x:.2s}", {{"x", 1}}, {}).ok());
  EXPECT_FALSE(TcpLineDriver::FormatFrame("{x", {{"x", 1}}, {}).ok());
}

}  // namespace
}  // namespace binpick::cell
