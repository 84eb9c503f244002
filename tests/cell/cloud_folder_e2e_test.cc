// The cloud_folder sensor source (clients/cell/cloud_folder_source.h): PLY/PCD files replayed in name order in
// their declared unit through the engine's bounded loader, with an optional sensor pose beside each file; its
// errors; its configuration; and the cell loop replaying rendered bin clouds through the real binpickd.

#include "clients/cell/cloud_folder_source.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "clients/cell/cell_loop.h"
#include "clients/cell/sensor_config.h"
#include "clients/cell/simulated_robot.h"
#include "engine/cloud/depth_image_cloud.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/mesh/mesh_import.h"
#include "tests/cell/bin_cell_fixture.h"
#include "tests/e2e/binpickd_process.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;
using binpick::testing::BinpickdProcess;
using binpick::testing::TempDir;

// An ASCII PLY of the finite points, coordinates multiplied by `units_per_m` (1000: a file in millimetres).
void WritePly(const std::string& path, const std::vector<Eigen::Vector3f>& points_m, double units_per_m) {
  std::vector<Eigen::Vector3f> finite;
  for (const Eigen::Vector3f& p : points_m) {
    if (p.allFinite()) finite.push_back(p);
  }
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\nelement vertex " << finite.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const Eigen::Vector3f& p : finite) {
    out << p.x() * units_per_m << " " << p.y() * units_per_m << " " << p.z() * units_per_m << "\n";
  }
}

// An ASCII PCD of the points, in metres.
void WritePcd(const std::string& path, const std::vector<Eigen::Vector3f>& points_m) {
  std::ofstream out(path);
  out << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << points_m.size()
      << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points_m.size() << "\nDATA ascii\n";
  for (const Eigen::Vector3f& p : points_m) out << p.x() << " " << p.y() << " " << p.z() << "\n";
}

std::vector<Eigen::Vector3f> Unpack(const std::string& packed) {
  return UnpackXyzCloud(packed, "", 1.0).value().points;
}

class CloudFolderSourceTest : public ::testing::Test {
 protected:
  void SetUp() override { std::filesystem::create_directories(folder_); }
  TempDir dir_;
  const std::string folder_ = dir_.file("clouds");
  const std::vector<Eigen::Vector3f> points_m_ = {{0.1f, 0.2f, 1.0f}, {-0.1f, 0.0f, 0.9f}, {0.0f, 0.05f, 1.1f}};
};

TEST_F(CloudFolderSourceTest, ReplaysPlyAndPcdFilesInNameOrderInTheirDeclaredUnit) {
  WritePly(folder_ + "/b_scan.ply", points_m_, 1000.0);  // millimetres
  WritePly(folder_ + "/a_scan.PLY", points_m_, 1000.0);
  { std::ofstream(folder_ + "/notes.txt") << "not a cloud"; }
  auto source = CloudFolderSource::Open(folder_, 1e-3);
  ASSERT_TRUE(source.ok()) << source.status();
  ASSERT_EQ((*source)->files().size(), 2u);
  EXPECT_NE((*source)->Describe().find("2 point clouds (mm)"), std::string::npos) << (*source)->Describe();
  for (const char* name : {"a_scan.PLY", "b_scan.ply"}) {
    auto frame = (*source)->Next();
    ASSERT_TRUE(frame.ok() && frame->has_value()) << frame.status();
    EXPECT_EQ((*frame)->label, name);
    EXPECT_TRUE((*frame)->cloud);
    EXPECT_FALSE((*frame)->in_world);
    const std::vector<Eigen::Vector3f> got = Unpack((*frame)->data);
    ASSERT_EQ(got.size(), points_m_.size());
    for (size_t i = 0; i < got.size(); ++i) EXPECT_LT((got[i] - points_m_[i]).norm(), 1e-6) << i;
  }
  auto end = (*source)->Next();
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end->has_value());
  // A list of files, a PCD in metres.
  WritePcd(folder_ + "/c.pcd", points_m_);
  auto listed = CloudFolderSource::OpenFiles({folder_ + "/c.pcd"}, 1.0);
  ASSERT_TRUE(listed.ok()) << listed.status();
  auto frame = (*listed)->Next();
  ASSERT_TRUE(frame.ok() && frame->has_value()) << frame.status();
  EXPECT_LT((Unpack((*frame)->data)[0] - points_m_[0]).norm(), 1e-6);
}

TEST_F(CloudFolderSourceTest, ASensorPoseBesideAFilePutsItsCloudInWorld) {
  WritePly(folder_ + "/scan.ply", points_m_, 1.0);
  {
    std::ofstream(folder_ + "/scan.json")
        << R"({"X_WS": {"position_m": [0.5, 0, 1], "quaternion_wxyz": [0, 1, 0, 0]}})";  // 180 deg about X
  }
  auto source = CloudFolderSource::Open(folder_, 1.0);
  ASSERT_TRUE(source.ok());
  auto frame = (*source)->Next();
  ASSERT_TRUE(frame.ok() && frame->has_value()) << frame.status();
  EXPECT_TRUE((*frame)->in_world);
  EXPECT_TRUE((*frame)->p_WS_m.isApprox(Eigen::Vector3d(0.5, 0, 1)));
  const std::vector<Eigen::Vector3f> got = Unpack((*frame)->data);
  ASSERT_EQ(got.size(), 3u);
  // p_W = X_WS * p_S: (0.1, 0.2, 1.0) -> (0.6, -0.2, 0.0).
  EXPECT_LT((got[0] - Eigen::Vector3f(0.6f, -0.2f, 0.0f)).norm(), 1e-6);
  // A sidecar without X_WS, or with a bad quaternion, is an error naming it.
  { std::ofstream(folder_ + "/scan.json") << R"({"pose": []})"; }
  auto again = CloudFolderSource::Open(folder_, 1.0);
  auto bad = (*again)->Next();
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("scan.json"), std::string::npos) << bad.status();
  { std::ofstream(folder_ + "/scan.json") << R"({"X_WS": {"position_m": [0, 0, 1], "quaternion_wxyz": [0, 0, 0, 0]}})"; }
  auto zero_q = CloudFolderSource::Open(folder_, 1.0);
  EXPECT_FALSE((*zero_q)->Next().ok());
}

TEST_F(CloudFolderSourceTest, MissingEmptyUnreadableAndOversizedInputsAreClearErrors) {
  auto missing = CloudFolderSource::Open(dir_.file("nowhere"), 1e-3);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("does not exist"), std::string::npos);
  auto empty = CloudFolderSource::Open(folder_, 1e-3);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("holds no .ply/.pcd"), std::string::npos) << empty.status();
  EXPECT_FALSE(CloudFolderSource::Open(folder_, 0.0).ok());
  EXPECT_FALSE(CloudFolderSource::OpenFiles({}, 1e-3).ok());
  EXPECT_EQ(CloudFolderSource::OpenFiles({folder_ + "/x.ply"}, 1e-3).status().code(), absl::StatusCode::kNotFound);
  // A truncated PLY: an error naming the file when it comes up.
  { std::ofstream(folder_ + "/cut.ply") << "ply\nformat ascii 1.0\nelement vertex 1000\nproperty float x\n"; }
  auto cut = CloudFolderSource::Open(folder_, 1e-3);
  ASSERT_TRUE(cut.ok());
  auto frame = (*cut)->Next();
  ASSERT_FALSE(frame.ok());
  EXPECT_NE(frame.status().message().find("cut.ply"), std::string::npos) << frame.status();
  // Beyond the point limit: refused before the points are read.
  std::filesystem::remove(folder_ + "/cut.ply");
  WritePly(folder_ + "/big.ply", points_m_, 1.0);
  CloudLoadLimits small;
  small.max_points = 2;
  auto big = CloudFolderSource::Open(folder_, 1.0, small);
  ASSERT_TRUE(big.ok());
  auto refused = (*big)->Next();
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted) << refused.status();
}

TEST_F(CloudFolderSourceTest, TheConfigurationNeedsDeclaredUnits) {
  const nlohmann::json ok = {{"kind", "cloud_folder"}, {"path", "clouds"}, {"units", "mm"}};
  auto parsed = ParseSensorConfig(ok, dir_.file(""));
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  const auto* clouds = std::get_if<CloudFolderConfig>(&*parsed);
  ASSERT_NE(clouds, nullptr);
  EXPECT_EQ(clouds->metres_per_unit, 1e-3);
  EXPECT_EQ(std::filesystem::path(clouds->path).lexically_normal().string(),
            std::filesystem::path(dir_.file("clouds")).lexically_normal().string());
  nlohmann::json no_units = ok;
  no_units.erase("units");
  auto refused = ParseSensorConfig(no_units, "");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("sensor.units"), std::string::npos) << refused.status();
  EXPECT_NE(refused.status().message().find("required"), std::string::npos) << refused.status();
  nlohmann::json km = ok;
  km["units"] = "km";
  EXPECT_NE(ParseSensorConfig(km, "").status().message().find("sensor.units: mm or m"), std::string::npos)
      << ParseSensorConfig(km, "").status();
}

// The rendered bin as two PLY files in millimetres, one in S and one with its sensor pose beside it: the loop sends
// both as clouds and the server finds the same parts in world in both.
TEST(CloudFolderE2E, TheCellLoopReplaysRecordedBinCloudsWithAndWithoutASensorPose) {
  TempDir dir;
  BinpickdProcess server(dir.file("binpick.db"));
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin = server.NewClient();
  absl::StatusOr<std::string> token = binpick::testing::SetUpDemoBinCell(admin);
  ASSERT_TRUE(token.ok()) << token.status();
  auto scene = binpick::testing::DemoBinScene(3, 5);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto cloud_S = DepthImageToCloud(scene->depth_m, 1.0, scene->camera);
  ASSERT_TRUE(cloud_S.ok());
  const std::string folder = dir.file("clouds");
  std::filesystem::create_directories(folder);
  WritePly(folder + "/scan_1.ply", cloud_S->points, 1000.0);
  WritePly(folder + "/scan_2.ply", cloud_S->points, 1000.0);
  {
    const Eigen::Quaterniond q(scene->X_WS.linear());
    const Eigen::Vector3d p = scene->X_WS.translation();
    std::ofstream(folder + "/scan_2.json") << "{\"X_WS\": {\"position_m\": [" << p.x() << ", " << p.y() << ", "
                                           << p.z() << "], \"quaternion_wxyz\": [" << q.w() << ", " << q.x() << ", "
                                           << q.y() << ", " << q.z() << "]}}";
  }
  auto source = CloudFolderSource::Open(folder, 1e-3);
  ASSERT_TRUE(source.ok()) << source.status();
  client::Client vision = server.NewClient(*token);
  CellLoopOptions options;
  options.cell = "cells/bin";
  options.X_W_place.translation() = Eigen::Vector3d(0.5, 0.3, 0.1);
  options.X_W_place.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  options.rpc_timeout = std::chrono::milliseconds(30000);
  options.picks_per_scan = 1;
  std::vector<v1::PlanPicksResponse> replies;
  options.on_reply = [&](int, const v1::PlanPicksResponse& reply) { replies.push_back(reply); };
  SimulatedRobot robot;
  std::ostringstream log;
  const CellRunSummary summary = RunCellLoop(options, vision, **source, robot, log);
  EXPECT_EQ(summary.stop, StopReason::kReplayFinished) << log.str();
  ASSERT_EQ(replies.size(), 2u) << log.str();
  for (const v1::PlanPicksResponse& reply : replies) {
    EXPECT_EQ(reply.frame(), "W");
    EXPECT_GE(reply.detections_size(), 2) << log.str();
  }
  // Every part found in the sensor-frame file is found within 1 mm in the world-frame one.
  for (const v1::Detection& a : replies[0].detections()) {
    double nearest_mm = 1e9;
    for (const v1::Detection& b : replies[1].detections()) {
      double d2 = 0;
      for (int i = 0; i < 3; ++i) d2 += std::pow(a.x_wo().position_m(i) - b.x_wo().position_m(i), 2);
      nearest_mm = std::min(nearest_mm, 1000 * std::sqrt(d2));
    }
    EXPECT_LT(nearest_mm, 1.0) << "detection " << a.id();
  }
  EXPECT_NE(log.str().find("scan_2.ply"), std::string::npos) << log.str();
}

}  // namespace
}  // namespace binpick::cell
