// The robot commands of one grasp, checked on the simulated robot: approach along the TCP axis, grasp, retreat up,
// place; an empty gripper skips the place; the first failing command ends the sequence.

#include "clients/cell/pick_motion.h"

#include <gtest/gtest.h>

#include "clients/cell/simulated_robot.h"

namespace binpick::cell {
namespace {

using Kind = RecordedCommand::Kind;

// A grasp pointing straight down (TCP +Z along -Z_W) at (0.4, -0.1, 0.05) m.
Eigen::Isometry3d DownGrasp() {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.translation() = Eigen::Vector3d(0.4, -0.1, 0.05);
  X_WT.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return X_WT;
}

CellLoopOptions Options() {
  CellLoopOptions options;
  options.X_W_place.translation() = Eigen::Vector3d(0.5, 0.3, 0.1);
  return options;
}

TEST(PickMotion, ApproachesGraspsRetreatsAndPlacesWithTheRightSpeeds) {
  SimulatedRobot robot;
  ASSERT_TRUE(robot.Connect().ok());
  const CellLoopOptions options = Options();
  const PickMotionResult result = RunPickMotion(robot, DownGrasp(), options, /*suction=*/false);
  ASSERT_TRUE(result.status.ok()) << result.status;
  EXPECT_FALSE(result.held_nothing);
  const std::vector<RecordedCommand>& c = robot.commands();
  ASSERT_EQ(c.size(), 8u);
  // Pre-grasp 80 mm back along -Z_T: straight above the grasp.
  EXPECT_EQ(c[0].kind, Kind::kMoveJ);
  EXPECT_TRUE(c[0].X_WT.translation().isApprox(Eigen::Vector3d(0.4, -0.1, 0.13)));
  EXPECT_EQ(c[0].speed.joint_rad_per_s, options.approach_speed.joint_rad_per_s);
  EXPECT_EQ(c[1].kind, Kind::kMoveL);
  EXPECT_TRUE(c[1].X_WT.isApprox(DownGrasp()));
  EXPECT_EQ(c[1].speed.linear_m_per_s, options.contact_speed.linear_m_per_s);
  EXPECT_EQ(c[2].gripper, GripperCommand::kClose);
  EXPECT_TRUE(c[3].X_WT.translation().isApprox(Eigen::Vector3d(0.4, -0.1, 0.15)));  // retreat 100 mm up in W
  EXPECT_EQ(c[4].kind, Kind::kMoveJ);
  EXPECT_TRUE(c[4].X_WT.translation().isApprox(Eigen::Vector3d(0.5, 0.3, 0.2)));    // above the place pose
  EXPECT_TRUE(c[5].X_WT.isApprox(options.X_W_place));
  EXPECT_EQ(c[5].speed.linear_m_per_s, options.contact_speed.linear_m_per_s);
  EXPECT_EQ(c[6].gripper, GripperCommand::kOpen);
  EXPECT_TRUE(c[7].X_WT.translation().isApprox(Eigen::Vector3d(0.5, 0.3, 0.2)));
}

TEST(PickMotion, SuctionGripperSwitchesTheVacuumInsteadOfClosing) {
  SimulatedRobot robot;
  ASSERT_TRUE(robot.Connect().ok());
  ASSERT_TRUE(RunPickMotion(robot, DownGrasp(), Options(), /*suction=*/true).status.ok());
  EXPECT_EQ(robot.commands()[2].gripper, GripperCommand::kSuctionOn);
  EXPECT_EQ(robot.commands()[6].gripper, GripperCommand::kSuctionOff);
}

TEST(PickMotion, AnEmptyGripperAfterTheRetreatSkipsThePlaceButStillOpens) {
  SimulatedRobotOptions missing;
  missing.fail_grasps = {1};
  SimulatedRobot robot(missing);
  ASSERT_TRUE(robot.Connect().ok());
  const PickMotionResult result = RunPickMotion(robot, DownGrasp(), Options(), /*suction=*/false);
  ASSERT_TRUE(result.status.ok()) << result.status;
  EXPECT_TRUE(result.held_nothing);
  ASSERT_EQ(robot.commands().size(), 5u);  // pre-grasp, grasp, close, retreat, open
  EXPECT_EQ(robot.commands()[4].gripper, GripperCommand::kOpen);
}

TEST(PickMotion, StopsAtTheFirstFailedCommandAndNamesIt) {
  SimulatedRobotOptions faulty;
  faulty.fault_at_command = 3;  // the close
  SimulatedRobot robot(faulty);
  ASSERT_TRUE(robot.Connect().ok());
  const PickMotionResult result = RunPickMotion(robot, DownGrasp(), Options(), /*suction=*/false);
  EXPECT_EQ(result.status.code(), absl::StatusCode::kAborted);
  EXPECT_EQ(result.step, "gripper close");
  EXPECT_FALSE(result.held_nothing);
  EXPECT_EQ(robot.commands().size(), 2u);  // nothing sent after the failure
}

}  // namespace
}  // namespace binpick::cell
