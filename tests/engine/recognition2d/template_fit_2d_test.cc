#include "engine/recognition2d/template_fit_2d.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "engine/geometry/angles.h"
#include "engine/recognition2d/planar_part_detector.h"

namespace binpick {
namespace {

constexpr double kTemplateMPerPx = 0.0005;

// An L: a 60 x 20 mm bar along +X_O and a 20 x 40 mm leg along +Y_O at its left end; O at the outer corner.
PartTemplate2d LTemplate() {
  cv::Mat mask = cv::Mat::zeros(140, 160, CV_8UC1);
  const int o = 10;  // O at mask pixel (10, 10)
  mask(cv::Rect(o, o, 120, 40)).setTo(255);
  mask(cv::Rect(o, o, 40, 120)).setTo(255);
  absl::StatusOr<PartTemplate2d> t = PartTemplate2d::FromMask(mask, kTemplateMPerPx, cv::Point2d(o - 0.5, o - 0.5));
  EXPECT_TRUE(t.ok()) << t.status();
  return *t;
}

PartTemplate2d DiscTemplate() {
  cv::Mat mask = cv::Mat::zeros(100, 100, CV_8UC1);
  cv::circle(mask, {50, 50}, 40, cv::Scalar(255), cv::FILLED);
  absl::StatusOr<PartTemplate2d> t = PartTemplate2d::FromMask(mask, kTemplateMPerPx, cv::Point2d(50, 50));
  EXPECT_TRUE(t.ok()) << t.status();
  return *t;
}

// The part posed at (x, y, yaw) in W, rasterised at 0.25 mm per px (ScaleHomography), as a blob in W.
struct PosedBlob {
  PlanarBlob blob;
  cv::RotatedRect rect_W;
};
PosedBlob RenderL(double x_m, double y_m, double yaw_rad) {
  const double m_per_px = 0.00025;
  const std::vector<cv::Point2d> outline_O = {{0, 0}, {0.06, 0}, {0.06, 0.02}, {0.02, 0.02}, {0.02, 0.06}, {0, 0.06}};
  std::vector<cv::Point> outline_I;
  for (const cv::Point2d& p : outline_O) {
    const double u = (x_m + std::cos(yaw_rad) * p.x - std::sin(yaw_rad) * p.y) / m_per_px;
    const double v = (y_m + std::sin(yaw_rad) * p.x + std::cos(yaw_rad) * p.y) / m_per_px;
    outline_I.emplace_back(cvRound(u * 16), cvRound(v * 16));
  }
  cv::Mat binary = cv::Mat::zeros(600, 600, CV_8UC1);
  cv::fillPoly(binary, std::vector<std::vector<cv::Point>>{outline_I}, cv::Scalar(255), cv::LINE_8, 4);
  const BlobContours blobs = FindBlobContours(binary);
  EXPECT_EQ(blobs.contours.size(), 1u);
  PosedBlob posed;
  posed.blob = BlobInPlane(blobs, 0, {0, 0}, ScaleHomography(m_per_px), 10.0);
  posed.rect_W = cv::minAreaRect(posed.blob.rings_Wf[0]);
  return posed;
}

TEST(TemplateFit2d, RecoversThePoseOfAPosedLWithinAFractionOfAMillimetre) {
  const TemplateFit2d fit = TemplateFit2d::Build(LTemplate());
  EXPECT_FALSE(fit.dense_candidates());
  for (double yaw_deg : {0.0, 37.0, 128.0, -100.0}) {
    const PosedBlob posed = RenderL(0.07, 0.075, yaw_deg * kDegToRad);
    const TemplateHypothesis2d h = fit.Fit(posed.blob, posed.rect_W, PlanarDetectionParams{});
    EXPECT_NEAR(h.t_W.x, 0.07, 3e-4) << yaw_deg;
    EXPECT_NEAR(h.t_W.y, 0.075, 3e-4) << yaw_deg;
    EXPECT_NEAR(WrapAngle(h.yaw - yaw_deg * kDegToRad), 0.0, 0.5 * kDegToRad) << yaw_deg;
    EXPECT_FALSE(h.mirrored);
    EXPECT_GT(h.iou, 0.9) << yaw_deg;
    EXPECT_LT(h.rms_m, 3e-4) << yaw_deg;
  }
}

TEST(TemplateFit2d, IouIsHighAtThePoseAndLowWhenShiftedByHalfThePart) {
  const TemplateFit2d fit = TemplateFit2d::Build(LTemplate());
  const PosedBlob posed = RenderL(0.07, 0.075, 0.0);
  TemplateHypothesis2d h;
  h.t_W = cv::Point2d(0.07, 0.075);
  EXPECT_GT(fit.Iou(posed.blob, h), 0.9);
  h.t_W.x += 0.03;
  EXPECT_LT(fit.Iou(posed.blob, h), 0.5);
}

TEST(TemplateFit2d, RectangleCandidatesAreFourPerFaceAndDenseForARoundTemplate) {
  const PosedBlob posed = RenderL(0.07, 0.075, 0.3);
  PlanarDetectionParams params;
  EXPECT_EQ(TemplateFit2d::Build(LTemplate()).Candidates(posed.blob, posed.rect_W, params).size(), 4u);
  params.allow_mirrored = true;
  EXPECT_EQ(TemplateFit2d::Build(LTemplate()).Candidates(posed.blob, posed.rect_W, params).size(), 8u);
  const TemplateFit2d disc = TemplateFit2d::Build(DiscTemplate());
  EXPECT_TRUE(disc.dense_candidates());
  params.allow_mirrored = false;
  params.dense_candidate_step_deg = 15.0;
  EXPECT_EQ(disc.Candidates(posed.blob, posed.rect_W, params).size(), 24u);
}

TEST(TemplateFit2d, RefinementMovesAnOffsetHypothesisOntoTheBlob) {
  const TemplateFit2d fit = TemplateFit2d::Build(LTemplate());
  const PosedBlob posed = RenderL(0.07, 0.075, 0.2);
  TemplateHypothesis2d start;
  start.t_W = cv::Point2d(0.0715, 0.0740);
  start.yaw = 0.2 + 2.0 * kDegToRad;
  std::vector<cv::Point2d> pts_W;
  for (const auto& ring : posed.blob.rings_W) pts_W.insert(pts_W.end(), ring.begin(), ring.end());
  const TemplateHypothesis2d refined = fit.Refine(pts_W, start, 12);
  EXPECT_LT(std::hypot(refined.t_W.x - 0.07, refined.t_W.y - 0.075), 3e-4);
  EXPECT_NEAR(refined.yaw, 0.2, 0.5 * kDegToRad);
  const TemplateHypothesis2d unrefined = fit.Refine(pts_W, start, 0);
  EXPECT_GT(unrefined.rms_m, refined.rms_m);
}

}  // namespace
}  // namespace binpick
