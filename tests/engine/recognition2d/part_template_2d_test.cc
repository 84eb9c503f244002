#include "engine/recognition2d/part_template_2d.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/sim/planar_part_shapes.h"

namespace binpick {
namespace {

// Rasterises a shape's polygon rings (even-odd) on the template's grid.
cv::Mat RasterisePolygon(const PlanarShape& shape, const PartTemplate2d& t) {
  cv::Mat m = cv::Mat::zeros(t.mask().size(), CV_8UC1);
  std::vector<std::vector<cv::Point>> rings;
  for (const auto& ring : shape.rings) {
    std::vector<cv::Point> r;
    for (const cv::Point2d& p : ring) {
      const cv::Point2d q = t.OToMask(p);
      r.emplace_back(cvRound(q.x * 256), cvRound(q.y * 256));
    }
    rings.push_back(r);
  }
  cv::fillPoly(m, rings, cv::Scalar(255), cv::LINE_8, 8);
  return m;
}

TEST(PartTemplate2d, MeshSilhouetteMatchesThePolygonForEveryTestShape) {
  for (const PlanarShape& shape : MakeAllPlanarTestShapes()) {
    auto t = PartTemplate2d::FromMesh(shape.mesh_O, 0.00025);
    ASSERT_TRUE(t.ok()) << t.status();
    const cv::Mat poly = RasterisePolygon(shape, *t);
    const double inter = cv::countNonZero(poly & t->mask()), uni = cv::countNonZero(poly | t->mask());
    EXPECT_GT(inter / uni, 0.99) << shape.name;
  }
}

TEST(PartTemplate2d, LJointHasTheExpectedAreaOriginAndSquareRectangle) {
  auto t = PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 0.0005);
  ASSERT_TRUE(t.ok());
  // Area: 70 x 26 + 26 x 44 mm^2 = 2964 mm^2.
  EXPECT_NEAR(t->area_m2() * 1e6, 2964.0, 80.0);  // + up to half a pixel around the perimeter
  // O is the centre of the 70 x 70 mm square; the mask pixel at O is empty (outside the L).
  const cv::Point2d o = t->p_mask_O();
  EXPECT_EQ(t->mask().at<uchar>(cvRound(o.y), cvRound(o.x)), 0);
  EXPECT_NEAR(t->MaskToO(o).x, 0.0, 1e-12);
  const cv::RotatedRect r = t->min_area_rect_O();
  EXPECT_NEAR(r.size.width, 0.070, 0.001);
  EXPECT_NEAR(r.size.height, 0.070, 0.001);
  EXPECT_NEAR(r.center.x, 0.0, 0.0005);
  // +X_O arm is at y < 0: the mask is set at O + (30, -22) mm, empty at O + (30, 22) mm.
  const cv::Point2d arm = t->OToMask({0.030, -0.022}), empty = t->OToMask({0.030, 0.022});
  EXPECT_EQ(t->mask().at<uchar>(cvRound(arm.y), cvRound(arm.x)), 255);
  EXPECT_EQ(t->mask().at<uchar>(cvRound(empty.y), cvRound(empty.x)), 0);
}

TEST(PartTemplate2d, FromMaskPngRoundTripsTheMask) {
  auto t = PartTemplate2d::FromMesh(MakeTBracketShape().mesh_O, 0.0005);
  ASSERT_TRUE(t.ok());
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", t->mask(), png));
  auto u = PartTemplate2d::FromMaskPng(std::string(png.begin(), png.end()), 0.0005, t->p_mask_O());
  ASSERT_TRUE(u.ok()) << u.status();
  EXPECT_NEAR(u->area_m2(), t->area_m2(), 1e-9);
  // Same O in part coordinates despite the added padding.
  EXPECT_NEAR(cv::norm(u->MaskToO(u->p_mask_O())), 0.0, 1e-12);
  EXPECT_NEAR(u->min_area_rect_O().center.x, t->min_area_rect_O().center.x, 1e-6);
}

TEST(PartTemplate2d, RejectsBadInput) {
  EXPECT_EQ(PartTemplate2d::FromMesh(TriangleMesh{}, 0.001).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 0.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 1e-7).status().code(),
            absl::StatusCode::kInvalidArgument);  // would be far too many pixels
  EXPECT_EQ(PartTemplate2d::FromMask(cv::Mat(), 0.001, {0, 0}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PartTemplate2d::FromMask(cv::Mat::zeros(50, 50, CV_8UC1), 0.001, {0, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);  // no silhouette
  EXPECT_EQ(PartTemplate2d::FromMask(cv::Mat::zeros(50, 50, CV_32F), 0.001, {0, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PartTemplate2d::FromMaskPng("not a png", 0.001, {0, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
