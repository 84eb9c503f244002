#include "engine/sim/depth_png_files.h"

#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace binpick {
namespace {

TEST(DepthPngFiles, IntrinsicsJsonHoldsEveryNumberExactlyInOrderWithTheQuaternionTurnedToWAtLeastZero) {
  const PinholeCamera camera{1280, 720, 912.3456789012345, 911.0000000000001, 640.123456789, 359.87654321};
  // A rotation whose quaternion Eigen gives with w < 0 (angle > pi about an axis, i.e. w = cos(angle / 2) < 0).
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = Eigen::AngleAxisd(4.0, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  X_WS.translation() = Eigen::Vector3d(0.1234567890123, -0.987654321, 1.5000000000000002);
  const Eigen::Quaterniond q(X_WS.linear());
  const double sign = q.w() < 0.0 ? -1.0 : 1.0;

  const nlohmann::ordered_json json = nlohmann::ordered_json::parse(DepthIntrinsicsJson(camera, 1e-4, X_WS));
  std::vector<std::string> keys;
  for (const auto& [key, value] : json.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px",
                                            "depth_scale_m", "X_WS"}));
  EXPECT_EQ(json["width_px"].get<int>(), 1280);
  EXPECT_EQ(json["height_px"].get<int>(), 720);
  EXPECT_EQ(json["fx_px"].get<double>(), camera.fx_px);  // exact: nlohmann prints doubles so they read back
  EXPECT_EQ(json["fy_px"].get<double>(), camera.fy_px);
  EXPECT_EQ(json["cx_px"].get<double>(), camera.cx_px);
  EXPECT_EQ(json["cy_px"].get<double>(), camera.cy_px);
  EXPECT_EQ(json["depth_scale_m"].get<double>(), 1e-4);
  const auto& position = json["X_WS"]["position_m"];
  const auto& quaternion = json["X_WS"]["quaternion_wxyz"];
  ASSERT_EQ(position.size(), 3u);
  ASSERT_EQ(quaternion.size(), 4u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(position[i].get<double>(), X_WS.translation()[i]);
  EXPECT_LT(q.w(), 0.0) << "the test pose must exercise the sign flip";
  EXPECT_EQ(quaternion[0].get<double>(), sign * q.w());
  EXPECT_EQ(quaternion[1].get<double>(), sign * q.x());
  EXPECT_EQ(quaternion[2].get<double>(), sign * q.y());
  EXPECT_EQ(quaternion[3].get<double>(), sign * q.z());
  EXPECT_GE(quaternion[0].get<double>(), 0.0);
}

}  // namespace
}  // namespace binpick
