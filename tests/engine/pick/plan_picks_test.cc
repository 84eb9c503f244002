// PlanPicks (engine/pick/plan_picks.h): the entry point's own checks before it hands over to the 3D or 2D pick.
#include "engine/pick/plan_picks.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/bin_pick_planner.h"

namespace binpick {
namespace {

TEST(PlanPicks, RefusesARequestWithNeitherOrBothOfACloudAndAnImage) {
  PickStageClock clock(std::chrono::system_clock::now() + std::chrono::minutes(1));
  PickRequest neither;
  EXPECT_EQ(PlanPicks(neither, &clock).status().code(), absl::StatusCode::kInvalidArgument);
  const PointCloud cloud;
  const cv::Mat gray(4, 4, CV_8UC1, cv::Scalar(0));
  PickRequest both;
  both.scene.cloud = &cloud;
  both.scene.gray = &gray;
  EXPECT_EQ(PlanPicks(both, &clock).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(PlanPicks, RefusesMaxDetectionsOutsideZeroToOneHundred) {
  PickOptions options;
  options.max_detections = -1;
  EXPECT_EQ(ValidatePickOptions(options).code(), absl::StatusCode::kInvalidArgument);
  options.max_detections = 101;
  const absl::Status over = ValidatePickOptions(options);
  EXPECT_EQ(over.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(over.message(), "max_detections must be 0..100 (0 = 8 for images, 4 for clouds)");
  options.max_detections = 100;
  EXPECT_TRUE(ValidatePickOptions(options).ok());
}

// The engine composes and inverts poses as rigid transforms; a scaled or sheared X_WS (a calibration written by
// hand as a 4x4 matrix) must be refused, not silently mapped.
TEST(PlanPicks, RefusesPosesThatAreNotRigidTransforms) {
  PickRequest request;
  EXPECT_TRUE(ValidatePickPoses(request).ok());
  request.gripper.X_GT.linear() *= 1.01;
  EXPECT_EQ(ValidatePickPoses(request).code(), absl::StatusCode::kInvalidArgument);
  request.gripper.X_GT = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear()(0, 1) = 0.2;  // sheared
  request.cell.emplace();
  request.cell->sensor_to_world = SensorToWorldMapping(X_WS);
  const absl::Status sheared = ValidatePickPoses(request);
  EXPECT_EQ(sheared.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(sheared.message().find("X_WS"), std::string::npos) << sheared.message();
  request.cell->sensor_to_world = SensorToWorldMapping(Eigen::Isometry3d::Identity());
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation().x() = std::nan("");
  request.cell->bin.emplace(X_WB, Eigen::Vector3d(0.4, 0.3, 0.2), 0.01);
  EXPECT_EQ(ValidatePickPoses(request).code(), absl::StatusCode::kInvalidArgument);
}

TEST(PlanPicks, RefusesAPathWithoutItsModels) {
  PickStageClock clock(std::chrono::system_clock::now() + std::chrono::minutes(1));
  const PointCloud cloud;
  PickRequest no_model;
  no_model.scene.cloud = &cloud;
  EXPECT_EQ(PlanPicks(no_model, &clock).status().code(), absl::StatusCode::kInvalidArgument);
  const cv::Mat gray(4, 4, CV_8UC1, cv::Scalar(0));
  PickRequest no_detector;
  no_detector.scene.gray = &gray;
  no_detector.cell.emplace();
  EXPECT_EQ(PlanPicks(no_detector, &clock).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
