#include "engine/recognition3d/detection_input_check.h"

#include <limits>

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

class DetectionInputCheckTest : public testing_parts::ElbowModelTest {
 protected:
  void SetUp() override {
    ElbowModelTest::SetUp();
    for (int i = 0; i < 100; ++i) cloud_S.points.emplace_back(0.001f * i, 0.0f, 0.8f);  // a line 0.8 m away
  }
  absl::StatusCode Check(const PointCloud& cloud, const DetectionParams& params) const {
    return CheckDetectionInput(*model, cloud, params).code();
  }
  PointCloud cloud_S;
};

TEST_F(DetectionInputCheckTest, AcceptsAPlausibleCloudAndDefaultParams) {
  EXPECT_TRUE(CheckDetectionInput(*model, cloud_S, {}).ok());
}

TEST_F(DetectionInputCheckTest, RejectsEachOutOfRangeParam) {
  const auto rejected = [&](auto&& spoil) {
    DetectionParams p;
    spoil(p);
    return Check(cloud_S, p) == absl::StatusCode::kInvalidArgument;
  };
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.max_instances = 0; }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.significance = 1.0; }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.time_budget_s = std::numeric_limits<double>::infinity(); }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.sampling_step_rel = 0.3; }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.references_per_round = 0; }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.prescore_tolerance_rel = 0.0; }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.verification.chance_inlier_rate = 1.0; }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.icp.max_distance_rel.clear(); }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.roi_S = Eigen::AlignedBox3d(); }));
  EXPECT_TRUE(rejected([](DetectionParams& p) {
    p.bin_planes_S.emplace_back(Eigen::Vector3d(0.0, 0.0, 2.0), 0.0);  // not a unit normal
  }));
  EXPECT_TRUE(rejected([](DetectionParams& p) { p.bin_plane_clearance_rel = -0.1; }));
}

TEST_F(DetectionInputCheckTest, RejectsEmptyAllNanTooLargeAndWrongUnitClouds) {
  EXPECT_EQ(Check(PointCloud{}, {}), absl::StatusCode::kInvalidArgument);
  PointCloud nan_cloud;
  nan_cloud.points.assign(10, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_EQ(Check(nan_cloud, {}), absl::StatusCode::kInvalidArgument);
  DetectionParams few;
  few.max_input_points = 50;
  EXPECT_EQ(Check(cloud_S, few), absl::StatusCode::kResourceExhausted);
  PointCloud mm = cloud_S;  // the same line in millimetres
  for (auto& p : mm.points) p *= 1000.0f;
  const absl::Status in_mm = CheckDetectionInput(*model, mm, {});
  EXPECT_EQ(in_mm.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(in_mm.message().find("millimetres"), std::string::npos) << in_mm.message();
  PointCloud km = cloud_S;  // metres given as kilometres
  for (auto& p : km.points) p *= 0.001f;
  EXPECT_EQ(Check(km, {}), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
