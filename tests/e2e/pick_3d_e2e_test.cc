// The 3D pick path end to end: a synthetic bin rendered as a 16-bit depth image, sent through the real client to
// the real binpickd, detections checked against ground truth (ADD-S at 10% of the diameter) and the grasps
// against the other instances.

#include <cmath>
#include <cstdlib>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "engine/cloud/packed_cloud.h"
#include "engine/mesh/mesh_import.h"
#include "engine/recognition3d/part_model.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/synthetic_bin.h"
#include "server/proto_convert.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"
#include "tests/e2e/plant_fixture.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;
using testing_parts::AddS;

class Pick3dE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    mesh_O_ = *ImportMesh(DemoPart().mesh().data(), MeshFileFormat::kObj, 1e-3);
    auto scene = DemoBinScene(3, 5);
    ASSERT_TRUE(scene.ok()) << scene.status();
    scene_ = std::move(*scene);

    client::Client c = server_.NewClient();
    ASSERT_TRUE(CreatePlantCatalog(c).ok());
    for (const char* id : {"bin", "no-calibration"}) {
      v1::CreateCellRequest cc;
      cc.set_cell_id(id);
      cc.mutable_cell()->set_default_part("parts/l-joint");
      cc.mutable_cell()->set_default_gripper("grippers/pg");
      cc.mutable_cell()->set_max_tilt_deg(60);
      *cc.mutable_cell()->mutable_bin()->mutable_x_wb() = server::PoseToProto(scene_.X_WB);
      for (double v : {0.40, 0.30, 0.20}) cc.mutable_cell()->mutable_bin()->add_inner_size_m(v);
      cc.mutable_cell()->mutable_bin()->set_wall_thickness_m(0.01);
      v1::Cell cell;
      ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
    }
    ASSERT_TRUE(CreateSensorToWorld(c, "bin", scene_.X_WS).ok());
  }

  v1::PlanPicksRequest DepthRequest(const std::string& cell) const { return DepthRequest(cell, scene_); }
  // The same sensor and bin (SyntheticBinParams defaults) with other contents.
  static v1::PlanPicksRequest DepthRequest(const std::string& cell, const SyntheticBinScene& scene) {
    v1::PlanPicksRequest req = DepthPickRequest(cell, scene);
    req.set_part("parts/l-joint");
    req.set_gripper("grippers/pg");
    return req;
  }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
  TriangleMesh mesh_O_;
  SyntheticBinScene scene_;
};

TEST_F(Pick3dE2E, FindsBinInstancesInWorldWithin10PercentAddSAndPlansGrasps) {
  client::Client c = server_.NewClient();
  auto context = c.NewContext();
  v1::PlanPicksResponse reply;
  const grpc::Status s = c.picks().PlanPicks(context.get(), DepthRequest("cells/bin"), &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(reply.frame(), "W");
  EXPECT_EQ(reply.calibration(), "cells/bin/calibrations/s2w");
  ASSERT_GE(reply.detections_size(), 1);
  auto model = PartModel::Build(mesh_O_);
  ASSERT_TRUE(model.ok());
  int matched = 0;
  for (const v1::Detection& d : reply.detections()) {
    const Eigen::Isometry3d X_WO = *server::PoseFromProto(d.x_wo(), "X_WO");
    double best = 1e9;
    for (const SyntheticInstance& truth : scene_.instances) best = std::min(best, AddS(**model, X_WO, truth.X_WO));
    matched += best < 0.1 * (*model)->diameter_m() ? 1 : 0;
    EXPECT_LT(d.p_value(), 0.01);
  }
  EXPECT_GE(matched, std::max(1, reply.detections_size() - 1)) << "at most one of the reported instances is off";
  const double top_adds = [&] {
    double best = 1e9;
    const Eigen::Isometry3d X_WO = *server::PoseFromProto(reply.detections(0).x_wo(), "X_WO");
    for (const SyntheticInstance& truth : scene_.instances) best = std::min(best, AddS(**model, X_WO, truth.X_WO));
    return best;
  }();
  EXPECT_LT(top_adds, 0.1 * (*model)->diameter_m()) << "the best detection is right";
  // Every grasp comes with a rank, a known grasp point and a tilt within the cell's limit; rejections say why.
  for (const v1::Grasp& g : reply.grasps()) {
    EXPECT_LE(g.tilt_deg(), 60.0 + 1e-6);
    EXPECT_FALSE(g.grasp_point().empty());
  }
  EXPECT_TRUE(reply.status() == v1::PICK_STATUS_GRASPS_FOUND || reply.status() == v1::PICK_STATUS_NOT_PICKABLE);
  EXPECT_EQ(reply.grasps_size() > 0, reply.status() == v1::PICK_STATUS_GRASPS_FOUND);
}

// "No parts" must not rest on recognition alone: an empty bin is NO_PARTS, but a bin holding something the part
// model does not match (here three shafts, searched for as L joints) is NOT_PICKABLE with the surface counted.
TEST_F(Pick3dE2E, EmptyBinIsNoPartsButUnrecognizedSurfaceIsNot) {
  client::Client c = server_.NewClient();
  auto model = PartModel::Build(mesh_O_);
  ASSERT_TRUE(model.ok());
  const int64_t tenth = static_cast<int64_t>((*model)->points_O().size() / 10);
  SyntheticBinParams params;
  params.seed = 3;
  params.num_instances = 0;
  auto empty = MakeSyntheticBinScene(mesh_O_, params);
  ASSERT_TRUE(empty.ok()) << empty.status();
  v1::PlanPicksResponse reply;
  grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), DepthRequest("cells/bin", *empty), &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(reply.status(), v1::PICK_STATUS_NO_PARTS);
  EXPECT_EQ(reply.detections_size(), 0);
  EXPECT_LT(reply.unexplained_points(), tenth);

  params.num_instances = 3;
  auto shafts = MakeSyntheticBinScene(testing_parts::Shaft(), params);
  ASSERT_TRUE(shafts.ok()) << shafts.status();
  reply.Clear();
  s = c.picks().PlanPicks(c.NewContext().get(), DepthRequest("cells/bin", *shafts), &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_EQ(reply.detections_size(), 0) << "an L joint was found among shafts";
  EXPECT_EQ(reply.status(), v1::PICK_STATUS_NOT_PICKABLE);
  EXPECT_GE(reply.unexplained_points(), tenth);
  // First the surface; a search its budget cut (nothing found, so it tries every reference) also says so after it.
  ASSERT_GE(reply.rejections_size(), 1);
  EXPECT_EQ(reply.rejections(0).reason(), v1::REJECTION_REASON_UNRECOGNIZED_SURFACE);
  if (reply.budget_exhausted()) EXPECT_EQ(reply.rejections(1).reason(), v1::REJECTION_REASON_BUDGET_EXHAUSTED);
  EXPECT_NE(reply.rejections(0).message().find("the bin is not empty"), std::string::npos) << reply.rejections(0).message();
}

TEST_F(Pick3dE2E, WithoutACellAnswersInTheSensorFrame) {
  client::Client c = server_.NewClient();
  v1::PlanPicksRequest req = DepthRequest("");
  req.clear_gripper();
  v1::PlanPicksResponse reply;
  const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(reply.frame(), "S");
  ASSERT_GE(reply.detections_size(), 1);
  auto model = PartModel::Build(mesh_O_);
  const Eigen::Isometry3d X_SO = *server::PoseFromProto(reply.detections(0).x_wo(), "X_SO");
  double best = 1e9;
  for (const SyntheticInstance& truth : scene_.instances) best = std::min(best, AddS(**model, X_SO, truth.X_SO));
  EXPECT_LT(best, 0.1 * (*model)->diameter_m());
  EXPECT_EQ(reply.grasps_size(), 0) << "no gripper: no unchecked grasps are offered";
  ASSERT_GE(reply.rejections_size(), 1);
  EXPECT_EQ(reply.rejections(0).reason(), v1::REJECTION_REASON_NO_GRIPPER);
}

TEST_F(Pick3dE2E, CloudInputAndBadCloudsAndMissingCalibration) {
  client::Client c = server_.NewClient();
  auto cloud_S = SyntheticSceneCloud_S(scene_);
  ASSERT_TRUE(cloud_S.ok());
  v1::PlanPicksRequest req;
  req.set_part("parts/l-joint");
  std::vector<Eigen::Vector3f> mm;
  for (const auto& p : cloud_S->points) {
    if (p.allFinite()) mm.push_back(1000.0f * p);
  }
  req.mutable_cloud()->set_points_xyz_f32(PackXyz(mm));
  req.mutable_cloud()->set_unit(v1::LENGTH_UNIT_MILLIMETRE);
  v1::PlanPicksResponse reply;
  grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_GE(reply.detections_size(), 1) << "unorganized cloud in mm";

  v1::PlanPicksRequest bad = req;
  bad.mutable_cloud()->set_points_xyz_f32("12345");
  EXPECT_EQ(c.picks().PlanPicks(c.NewContext().get(), bad, &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  bad = req;
  bad.mutable_cloud()->clear_unit();
  EXPECT_EQ(c.picks().PlanPicks(c.NewContext().get(), bad, &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  bad = req;
  const float nan3[3] = {NAN, NAN, NAN};
  bad.mutable_cloud()->set_points_xyz_f32(std::string(reinterpret_cast<const char*>(nan3), 12));
  EXPECT_EQ(c.picks().PlanPicks(c.NewContext().get(), bad, &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  bad = DepthRequest("cells/bin");
  bad.mutable_depth_image()->set_fx_px(0);
  EXPECT_EQ(c.picks().PlanPicks(c.NewContext().get(), bad, &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const grpc::Status missing = c.picks().PlanPicks(c.NewContext().get(), DepthRequest("cells/no-calibration"), &reply);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(missing.error_message().find("SENSOR_TO_WORLD"), std::string::npos) << missing.error_message();
}

// Magenta (the instance outline colour) pixels of a decoded debug picture within radius_px of a pixel.
int OutlinePixelsNear(const cv::Mat& bgr, const Eigen::Vector2d& at, double radius_px) {
  int n = 0;
  for (int v = std::max(0, static_cast<int>(at.y() - radius_px)); v < std::min(bgr.rows, static_cast<int>(at.y() + radius_px)); ++v) {
    for (int u = std::max(0, static_cast<int>(at.x() - radius_px)); u < std::min(bgr.cols, static_cast<int>(at.x() + radius_px)); ++u) {
      const cv::Vec3b& c = bgr.at<cv::Vec3b>(v, u);
      if (c[0] > 200 && c[1] < 60 && c[2] > 200 && (Eigen::Vector2d(u, v) - at).norm() <= radius_px) ++n;
    }
  }
  return n;
}

int OutlinePixels(const cv::Mat& bgr) {
  return OutlinePixelsNear(bgr, Eigen::Vector2d(bgr.cols / 2.0, bgr.rows / 2.0), 1e6);
}

// For looking at the pictures: BINPICK_DEBUG_PNG_DIR=/some/dir e2e_tests --gtest_filter='*DebugPicture*'
void KeepPicture(const std::string& png, const std::string& name) {
  if (const char* dir = std::getenv("BINPICK_DEBUG_PNG_DIR"); dir != nullptr) {
    std::ofstream(std::string(dir) + "/" + name, std::ios::binary) << png;
  }
}

TEST_F(Pick3dE2E, DebugPictureOfADepthPickOutlinesEveryDetection) {
  client::Client c = server_.NewClient();
  v1::PlanPicksRequest req = DepthRequest("cells/bin");
  v1::PlanPicksResponse plain;
  ASSERT_TRUE(c.picks().PlanPicks(c.NewContext().get(), req, &plain).ok());
  EXPECT_TRUE(plain.debug_png().empty()) << "only on request";
  req.set_debug_png(true);
  v1::PlanPicksResponse reply;
  const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_FALSE(reply.debug_png().empty());
  KeepPicture(reply.debug_png(), "pick3d_depth.png");
  const std::vector<uchar> bytes(reply.debug_png().begin(), reply.debug_png().end());
  const cv::Mat picture = cv::imdecode(bytes, cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty()) << "a decodable PNG";
  EXPECT_EQ(picture.cols, scene_.camera.width_px);
  EXPECT_EQ(picture.rows, scene_.camera.height_px);
  ASSERT_GE(reply.detections_size(), 1);
  auto model = PartModel::Build(mesh_O_);
  ASSERT_TRUE(model.ok());
  const Eigen::Vector3d c_O = mesh_O_.Bounds().center();
  for (const v1::Detection& d : reply.detections()) {
    const Eigen::Isometry3d X_WO = *server::PoseFromProto(d.x_wo(), "X_WO");
    const Eigen::Vector3d p_S = scene_.X_WS.inverse() * X_WO * c_O;
    const Eigen::Vector2d at = scene_.camera.Project(p_S);
    const double radius_px = 0.6 * (*model)->diameter_m() * scene_.camera.fx_px / p_S.z();
    EXPECT_GE(OutlinePixelsNear(picture, at, radius_px), 20)
        << "detection " << d.id() << " at (" << at.transpose() << ") px is not outlined";
  }
  // Outlines, not fills: a small share of the picture.
  EXPECT_LT(OutlinePixels(picture), picture.total() / 10);
  // The best grasp is drawn (white) at its projected TCP position.
  if (reply.grasps_size() > 0) {
    const Eigen::Isometry3d X_WT = *server::PoseFromProto(reply.grasps(0).x_wt(), "X_WT");
    const Eigen::Vector2d at = scene_.camera.Project(scene_.X_WS.inverse() * X_WT.translation());
    int white = 0;
    for (int v = static_cast<int>(at.y()) - 4; v <= static_cast<int>(at.y()) + 4; ++v) {
      for (int u = static_cast<int>(at.x()) - 4; u <= static_cast<int>(at.x()) + 4; ++u) {
        if (u < 0 || v < 0 || u >= picture.cols || v >= picture.rows) continue;
        const cv::Vec3b p = picture.at<cv::Vec3b>(v, u);
        white += p[0] > 230 && p[1] > 230 && p[2] > 230;
      }
    }
    EXPECT_GT(white, 0) << "grasp 1 marker at " << at.transpose();
  }
}

TEST_F(Pick3dE2E, DebugPictureOfAnUnorganizedCloudIsATopViewWithOutlines) {
  client::Client c = server_.NewClient();
  auto cloud_S = SyntheticSceneCloud_S(scene_);
  ASSERT_TRUE(cloud_S.ok());
  v1::PlanPicksRequest req;
  req.set_part("parts/l-joint");
  req.set_gripper("grippers/pg");
  req.set_debug_png(true);
  std::vector<Eigen::Vector3f> mm;
  for (const auto& p : cloud_S->points) {
    if (p.allFinite()) mm.push_back(1000.0f * p);
  }
  req.mutable_cloud()->set_points_xyz_f32(PackXyz(mm));
  req.mutable_cloud()->set_unit(v1::LENGTH_UNIT_MILLIMETRE);
  v1::PlanPicksResponse reply;
  const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
  ASSERT_TRUE(s.ok()) << s.error_message();
  KeepPicture(reply.debug_png(), "pick3d_cloud_top.png");
  const std::vector<uchar> bytes(reply.debug_png().begin(), reply.debug_png().end());
  const cv::Mat picture = cv::imdecode(bytes, cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty());
  EXPECT_NEAR(std::max(picture.cols, picture.rows), 800, 1) << "top view: the longer side 760 px + margins";
  ASSERT_GE(reply.detections_size(), 1);
  EXPECT_GE(OutlinePixels(picture), 20 * reply.detections_size());
}

}  // namespace
}  // namespace binpick::testing

namespace binpick::testing {
namespace {

// A 300 mm cube around the TCP, in mm: a "gripper" that collides with everything it is placed at.
v1::Gripper GiantCubeGripper() {
  v1::Gripper gripper;
  gripper.set_kind(v1::GRIPPER_KIND_PARALLEL);
  std::string obj;
  for (int i = 0; i < 8; ++i) {
    obj += "v " + std::to_string(i & 1 ? 150 : -150) + " " + std::to_string(i & 2 ? 150 : -150) + " " +
           std::to_string(i & 4 ? 150 : -150) + "\n";
  }
  // 12 outward triangles of the cube (vertex i has x = bit 0, y = bit 1, z = bit 2).
  obj += "f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\nf 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n";
  v1::Mesh* mesh = gripper.mutable_mesh();
  mesh->set_data(obj);
  mesh->set_format(v1::MESH_FORMAT_OBJ);
  mesh->set_unit(v1::LENGTH_UNIT_MILLIMETRE);
  return gripper;
}

int MatchedDetections(const v1::PlanPicksResponse& reply, const PartModel& model, const SyntheticBinScene& scene) {
  int matched = 0;
  for (const v1::Detection& d : reply.detections()) {
    const Eigen::Isometry3d X_WO = *server::PoseFromProto(d.x_wo(), "X_WO");
    double best = 1e9;
    for (const SyntheticInstance& truth : scene.instances) best = std::min(best, AddS(model, X_WO, truth.X_WO));
    matched += best < 0.1 * model.diameter_m() ? 1 : 0;
  }
  return matched;
}

// Revisions restart at 1 when a resource is deleted and created again under the same name, so derived data cached
// by name + revision (the gripper's collision scene, the part's voting model) was the old geometry's: the
// collision test ran against the deleted gripper. Caches are keyed by content.
TEST_F(Pick3dE2E, RecreatedGripperAndPartAreUsedWithTheirNewGeometry) {
  client::Client c = server_.NewClient();
  const auto create_gripper = [&](const v1::Gripper& g) {
    v1::CreateGripperRequest cg;
    cg.set_gripper_id("swap");
    *cg.mutable_gripper() = g;
    v1::Gripper created;
    const grpc::Status s = c.grippers().CreateGripper(c.NewContext().get(), cg, &created);
    EXPECT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(created.revision(), 1);
  };
  const auto plan = [&](const std::string& part, const std::string& gripper) {
    v1::PlanPicksRequest req = DepthRequest("cells/bin");
    req.set_part(part);
    req.set_gripper(gripper);
    v1::PlanPicksResponse reply;
    const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return reply;
  };
  v1::Gripper demo = DemoGripper();
  ASSERT_TRUE(client::LoadSpecFile(DemoFile("parallel_gripper.spec.json"), &demo).ok());
  create_gripper(demo);
  const v1::PlanPicksResponse before = plan("parts/l-joint", "grippers/swap");
  ASSERT_GT(before.grasps_size(), 0) << "the demo gripper fits somewhere in this bin";

  v1::DeleteGripperRequest dg;
  dg.set_name("grippers/swap");
  google::protobuf::Empty empty;
  ASSERT_TRUE(c.grippers().DeleteGripper(c.NewContext().get(), dg, &empty).ok());
  create_gripper(GiantCubeGripper());
  const v1::PlanPicksResponse after = plan("parts/l-joint", "grippers/swap");
  EXPECT_EQ(after.grasps_size(), 0) << "a 300 mm cube at the TCP collides wherever it goes";
  EXPECT_GT(after.rejections_size(), 0);

  // The part: the L joint, then under the same name the suction cup's mesh (not an L).
  auto model = PartModel::Build(mesh_O_);
  ASSERT_TRUE(model.ok());
  const auto create_part = [&](const std::string& mesh_file) {
    v1::CreatePartRequest cp;
    cp.set_part_id("swap");
    *cp.mutable_part() = DemoPart();
    *cp.mutable_part()->mutable_mesh() = *client::LoadMeshFile(DemoFile(mesh_file), "mm");
    v1::Part created;
    const grpc::Status s = c.parts().CreatePart(c.NewContext().get(), cp, &created);
    EXPECT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(created.revision(), 1);
  };
  create_part("l_pipe_joint.obj");
  EXPECT_GE(MatchedDetections(plan("parts/swap", "grippers/pg"), **model, scene_), 1);
  v1::DeletePartRequest dp;
  dp.set_name("parts/swap");
  ASSERT_TRUE(c.parts().DeletePart(c.NewContext().get(), dp, &empty).ok());
  create_part("vacuum_gripper.obj");
  EXPECT_EQ(MatchedDetections(plan("parts/swap", "grippers/pg"), **model, scene_), 0)
      << "L joints were found with the L joint's model after its mesh was replaced";
}

}  // namespace
}  // namespace binpick::testing
