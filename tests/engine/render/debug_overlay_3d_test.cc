#include "engine/render/debug_overlay_3d.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include "engine/common/file_contents.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/synthetic_bin.h"

namespace binpick {
namespace {

// The demo bin: 8 L joints in the default 400 x 300 x 200 mm bin seen from 1 m above, 640 x 480.
class DebugOverlay3dLayoutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> obj =
        ReadFileContents(std::string(BINPICK_SOURCE_DIR) + "/data/demo/l_pipe_joint.obj");
    ASSERT_TRUE(obj.ok()) << obj.status();
    absl::StatusOr<TriangleMesh> mesh = ImportMesh(*obj, MeshFileFormat::kObj, 1e-3);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    mesh_O_ = *std::move(mesh);
    params_.seed = 7;
    params_.num_instances = 8;
    absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(mesh_O_, params_);
    ASSERT_TRUE(scene.ok()) << scene.status();
    scene_ = *std::move(scene);
    absl::StatusOr<PointCloud> cloud = SyntheticSceneCloud_S(scene_);
    ASSERT_TRUE(cloud.ok()) << cloud.status();
    cloud_S_ = *std::move(cloud);
  }

  // The bin's outer corners (floor to rim) in S.
  std::vector<Eigen::Vector3d> BinCorners_S() const {
    const Eigen::Isometry3d X_SB = scene_.X_WS.inverse() * scene_.X_WB;
    const double hx = 0.5 * params_.bin_inner_size_m.x() + params_.bin_wall_thickness_m;
    const double hy = 0.5 * params_.bin_inner_size_m.y() + params_.bin_wall_thickness_m;
    std::vector<Eigen::Vector3d> corners;
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        for (double z : {0.0, params_.bin_inner_size_m.z()}) {
          corners.push_back(X_SB * Eigen::Vector3d(sx * hx, sy * hy, z));
        }
      }
    }
    return corners;
  }

  // Fraction of the picture inside the convex hull of the bin's projected corners.
  double BinCoverage(const DebugView3d& view) const {
    std::vector<cv::Point2f> pts;
    for (const Eigen::Vector3d& p_S : BinCorners_S()) {
      const Eigen::Vector2d uv = view.Project(p_S);
      pts.emplace_back(static_cast<float>(std::clamp(uv.x(), 0.0, 1.0 * view.width_px)),
                       static_cast<float>(std::clamp(uv.y(), 0.0, 1.0 * view.height_px)));
    }
    std::vector<cv::Point2f> hull;
    cv::convexHull(pts, hull);
    return cv::contourArea(hull) / (1.0 * view.width_px * view.height_px);
  }

  // Every instance found, a grasp with a long name on each of the first five, rejections on all of them: the
  // crowded case where labels used to overlap.
  DebugOverlay3d CrowdedOverlay() const {
    DebugOverlay3d overlay;
    overlay.part_mesh_O = &mesh_O_;
    overlay.caption = "parts/demo-l-joint  8 found, 5 grasps, 90 rejected  PICK_STATUS_GRASPS_FOUND";
    const Eigen::Isometry3d X_SW = scene_.X_WS.inverse();
    int id = 0;
    for (const SyntheticInstance& inst : scene_.instances) {
      const Eigen::Isometry3d X_SO = X_SW * inst.X_WO;
      overlay.instances.push_back({id, X_SO, 0.3 + 0.05 * id});
      if (id < 5) {
        overlay.grasps.push_back({id + 1, id, X_SO * Eigen::Translation3d(0.01, 0, 0),
                                  id % 2 == 0 ? "edge_x_outer_corner" : "arm_y_end_bottom"});
      }
      for (int k = 0; k < 10; ++k) {
        overlay.rejected.push_back({id, X_SO * Eigen::Translation3d(0.003 * k, 0, 0), "TILT"});
      }
      ++id;
    }
    return overlay;
  }

  TriangleMesh mesh_O_;
  SyntheticBinParams params_;
  SyntheticBinScene scene_;
  PointCloud cloud_S_;
};

TEST_F(DebugOverlay3dLayoutTest, ZoomedViewSpendsAtLeast60PercentOfThePictureOnTheBin) {
  absl::StatusOr<DebugView3d> view = ChooseDebugView3d(cloud_S_, &scene_.camera);
  ASSERT_TRUE(view.ok()) << view.status();
  const double before = BinCoverage(*view);
  const DebugView3d zoomed = ZoomDebugView3d(*view, BinCorners_S());
  EXPECT_EQ(zoomed.width_px, 640);
  EXPECT_EQ(zoomed.height_px, 480);
  EXPECT_GE(BinCoverage(zoomed), 0.60) << "unzoomed: " << before;
  std::printf("bin covers %.1f %% of the picture unzoomed, %.1f %% zoomed (zoom %.2f)\n", 100 * before,
              100 * BinCoverage(zoomed), zoomed.grid_zoom);
  EXPECT_LT(before, 0.40) << "the demo bin from 1 m fills little of the sensor's own picture";
  // The zoomed depth picture shows the cloud's own pixels: the bin rim (the nearest surface) is seen, no holes.
  absl::StatusOr<cv::Mat> picture = RenderDebugOverlay3d(cloud_S_, zoomed, DebugOverlay3d{});
  ASSERT_TRUE(picture.ok()) << picture.status();
  cv::Mat gray;
  cv::cvtColor(*picture, gray, cv::COLOR_BGR2GRAY);
  const cv::Rect centre(200, 150, 240, 180);  // inside the bin
  EXPECT_GT(cv::countNonZero(gray(centre)), 0.98 * centre.area()) << "a zoomed depth picture without holes";
}

TEST_F(DebugOverlay3dLayoutTest, LabelsOfACrowdedBinNeverOverlapNorCoverCaptionOrLegend) {
  absl::StatusOr<DebugView3d> view = ChooseDebugView3d(cloud_S_, &scene_.camera);
  ASSERT_TRUE(view.ok());
  for (const DebugView3d& v : {*view, ZoomDebugView3d(*view, BinCorners_S())}) {
    DebugLabelLayout layout;
    absl::StatusOr<cv::Mat> picture = RenderDebugOverlay3d(cloud_S_, v, CrowdedOverlay(), &layout);
    ASSERT_TRUE(picture.ok()) << picture.status();
    ASSERT_EQ(layout.label_boxes.size() + layout.labels_dropped, 8u + 5u);
    EXPECT_EQ(layout.labels_dropped, 0);
    const cv::Rect whole(0, 0, picture->cols, picture->rows);
    for (size_t i = 0; i < layout.label_boxes.size(); ++i) {
      const cv::Rect& a = layout.label_boxes[i];
      EXPECT_EQ(a & whole, a) << "label " << i << " leaves the picture";
      for (const cv::Rect& band : layout.reserved) EXPECT_EQ((a & band).area(), 0) << "label " << i << " on a band";
      for (size_t j = i + 1; j < layout.label_boxes.size(); ++j) {
        EXPECT_EQ((a & layout.label_boxes[j]).area(), 0) << "labels " << i << " and " << j << " overlap";
      }
    }
  }
}

TEST(ZoomDebugView3d, LeavesTheViewAloneForARegionBehindThePinholeOrLargerThanThePicture) {
  DebugView3d view;
  view.camera.fx_px = view.camera.fy_px = 500;
  view.camera.cx_px = 320;
  view.camera.cy_px = 240;
  view.camera.width_px = view.width_px = view.grid_width_px = 640;
  view.camera.height_px = view.height_px = view.grid_height_px = 480;
  const DebugView3d behind = ZoomDebugView3d(view, {{0, 0, -1}, {0.1, 0.1, 1}});
  EXPECT_EQ(behind.grid_zoom, 1.0);
  const DebugView3d huge = ZoomDebugView3d(view, {{-5, -5, 1}, {5, 5, 1}});
  EXPECT_EQ(huge.grid_zoom, 1.0);
  EXPECT_EQ(huge.camera.fx_px, 500);
  const DebugView3d small = ZoomDebugView3d(view, {{-0.01, -0.01, 1}, {0.01, 0.01, 1}}, 10, 4.0);
  EXPECT_EQ(small.grid_zoom, 4.0) << "capped";
  const Eigen::Vector2d centre = small.Project({0, 0, 1});
  EXPECT_NEAR(centre.x(), 320, 1e-9);
  EXPECT_NEAR(centre.y(), 240, 1e-9);
}

}  // namespace
}  // namespace binpick
