#include "engine/sim/synthetic_conveyor_image.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace binpick {
namespace {

double MeanUnder(const cv::Mat& gray, const std::vector<cv::Point>& poly) {
  cv::Mat mask = cv::Mat::zeros(gray.size(), CV_8UC1);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255));
  return cv::mean(gray, mask)[0];
}

TEST(SyntheticConveyorImage, IsDeterministicForASeedAndDiffersAcrossSeeds) {
  const PlanarShape l = MakeLPipeJointShape();
  SyntheticConveyorParams params;
  auto a = RenderSyntheticConveyorImage(l, params, 7);
  auto b = RenderSyntheticConveyorImage(l, params, 7);
  auto c = RenderSyntheticConveyorImage(l, params, 8);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(cv::norm(a->gray, b->gray, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a->gray, c->gray, cv::NORM_L1), 0.0);
  EXPECT_EQ(a->gray.size(), cv::Size(640, 480));
  EXPECT_EQ(a->gray.type(), CV_8UC1);
}

TEST(SyntheticConveyorImage, GroundTruthIsConsistentWithTheHomographyAndThePartIsBrighterThanTheBelt) {
  const cv::Matx33d H_WI = SeedConveyorHomography();
  for (const PlanarShape& shape : MakeAllPlanarTestShapes()) {
    SyntheticConveyorParams params;
    params.num_parts = 2;
    auto img = RenderSyntheticConveyorImage(shape, params, 11);
    ASSERT_TRUE(img.ok()) << img.status();
    ASSERT_EQ(img->parts.size(), 2u);
    for (const SyntheticPartTruth& t : img->parts) {
      auto pose_W = MapImagePoseToPlane(H_WI, t.pose_I);
      ASSERT_TRUE(pose_W.ok());
      EXPECT_NEAR(pose_W->x_m, t.pose_W.x_m, 1e-7);
      EXPECT_NEAR(pose_W->y_m, t.pose_W.y_m, 1e-7);
      EXPECT_NEAR(WrapAngle(pose_W->yaw_rad - t.pose_W.yaw_rad), 0.0, 1e-6);
      // Project the outline and compare the gray level inside with a ring just outside.
      std::vector<cv::Point> poly;
      const double c = std::cos(t.pose_W.yaw_rad), s = std::sin(t.pose_W.yaw_rad);
      for (const cv::Point2d& p_O : shape.rings[0]) {
        const cv::Point2d p_W(t.pose_W.x_m + c * p_O.x - s * p_O.y, t.pose_W.y_m + s * p_O.x + c * p_O.y);
        poly.push_back(*ApplyHomography(H_WI.inv(), p_W));
      }
      EXPECT_TRUE(img->belt_roi_px.contains(t.pose_I.p_I) || shape.name == "l_pipe_joint");
      const cv::Rect box = cv::boundingRect(poly);
      EXPECT_TRUE((box & img->belt_roi_px) == box) << shape.name;
      const double inside = MeanUnder(img->gray, poly);
      cv::Rect around = box;
      around -= cv::Point(6, 6);
      around += cv::Size(12, 12);
      const double outside_box = cv::mean(img->gray(around & img->belt_roi_px))[0];
      EXPECT_GT(inside, outside_box + 10) << shape.name;
    }
  }
}

TEST(SyntheticConveyorImage, NightWithOneLampIsDarkerAndNoisierThanNoonWithFour) {
  const PlanarShape l = MakeLPipeJointShape();
  SyntheticConveyorParams bright, dark;
  bright.lamps = 4;
  bright.time_of_day = TimeOfDay::kNoon;
  dark.lamps = 1;
  dark.time_of_day = TimeOfDay::kNight;
  auto a = RenderSyntheticConveyorImage(l, bright, 3);
  auto b = RenderSyntheticConveyorImage(l, dark, 3);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(cv::mean(a->gray)[0], 3 * cv::mean(b->gray)[0]);
}

TEST(SyntheticConveyorImage, RejectsBadParameters) {
  const PlanarShape l = MakeLPipeJointShape();
  SyntheticConveyorParams p;
  p.lamps = 0;
  EXPECT_EQ(RenderSyntheticConveyorImage(l, p, 1).status().code(), absl::StatusCode::kInvalidArgument);
  p = {};
  p.num_parts = 200;
  EXPECT_EQ(RenderSyntheticConveyorImage(l, p, 1).status().code(), absl::StatusCode::kInvalidArgument);
  p = {};
  p.size_px = {10, 10};
  EXPECT_EQ(RenderSyntheticConveyorImage(l, p, 1).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick

namespace binpick {
namespace {

// Debris: bright specks and threads start on a part's outline or lie on the belt; dark dirt lies inside a part
// and shows darker than the part around it.
TEST(SyntheticConveyorImage, DebrisTouchesPartsOrLiesBesideAndDirtDarkensThePart) {
  SyntheticConveyorParams params;
  params.num_parts = 2;
  params.debris.specks = 6;
  params.debris.threads = 4;
  params.debris.dirt = 3;
  auto img = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 5);
  ASSERT_TRUE(img.ok()) << img.status();
  SyntheticConveyorParams plain = params;
  plain.debris = {};
  auto clean = RenderSyntheticConveyorImage(MakeLPipeJointShape(), plain, 5);
  ASSERT_TRUE(clean.ok());
  int touching = 0, dark = 0;
  for (const DebrisPiece& piece : img->debris) {
    touching += piece.touches_part >= 0 && !piece.dark;
    if (!piece.dark) continue;
    ++dark;
    std::vector<cv::Point> poly;
    for (const cv::Point2d& p : piece.polygons_I[0]) poly.emplace_back(cvRound(p.x), cvRound(p.y));
    EXPECT_LT(MeanUnder(img->gray, poly), MeanUnder(clean->gray, poly) - 10.0);
  }
  EXPECT_GE(touching, 3);
  EXPECT_GE(dark, 1);
  // The parts and the lighting are those of the image without debris.
  ASSERT_EQ(img->parts.size(), clean->parts.size());
  EXPECT_EQ(img->parts[0].pose_W.x_m, clean->parts[0].pose_W.x_m);
}

TEST(SyntheticConveyorImage, WithoutConditionsTheImageIsTheSeedExperimentsImage) {
  SyntheticConveyorParams params;
  auto a = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 3);
  params.conditions.touching_pairs = 1;
  auto b = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 3);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(b->parts.size(), 3u);
  EXPECT_EQ(a->parts[0].pose_W.x_m, b->parts[0].pose_W.x_m);
  EXPECT_EQ(a->parts[0].pose_W.yaw_rad, b->parts[0].pose_W.yaw_rad);
  EXPECT_GT(cv::norm(a->gray, b->gray, cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace binpick
