#include "engine/recognition2d/detection_verdict.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(DetectionVerdict, LowContrastIsTooDarkOnADarkImageAndLowContrastOtherwise) {
  ImageQuality q;
  q.contrast_levels = 8.0;
  q.mean_level = 20.0;
  EXPECT_EQ(LowContrastVerdict(q, 12.0), ImageVerdict::kTooDark);
  q.mean_level = 120.0;
  EXPECT_EQ(LowContrastVerdict(q, 12.0), ImageVerdict::kLowContrast);
  q.contrast_levels = 12.0;
  EXPECT_EQ(LowContrastVerdict(q, 12.0), std::nullopt);
}

TEST(DetectionVerdict, BorderRuleRejectsABoxTouchingTheRoiEdge) {
  BlobRejection rej;
  EXPECT_TRUE(PassesBorderRule(cv::Rect(1, 1, 10, 10), cv::Size(12, 12), &rej));
  EXPECT_FALSE(PassesBorderRule(cv::Rect(0, 5, 10, 10), cv::Size(100, 100), &rej));
  EXPECT_EQ(rej.reason, BlobRejectionReason::kTouchesBorder);
  EXPECT_FALSE(PassesBorderRule(cv::Rect(5, 5, 10, 10), cv::Size(100, 15), &rej));
}

TEST(DetectionVerdict, AreaRuleSetsTheRatioAndRejectsOutsideTheRange) {
  const PlanarDetectionParams params;  // 0.80 .. 1.25
  BlobRejection rej;
  EXPECT_TRUE(PassesAreaRule(1.2e-3, 1e-3, params, &rej));
  EXPECT_DOUBLE_EQ(rej.area_ratio, 1.2);
  EXPECT_FALSE(PassesAreaRule(0.7e-3, 1e-3, params, &rej));
  EXPECT_EQ(rej.reason, BlobRejectionReason::kAreaMismatch);
  EXPECT_NE(rej.message.find("mm^2"), std::string::npos) << rej.message;
  EXPECT_FALSE(PassesAreaRule(1.3e-3, 1e-3, params, &rej));
}

TEST(DetectionVerdict, ShapeRuleComparesSortedRectangleSides) {
  const PlanarDetectionParams params;  // 20 %
  const cv::RotatedRect rect_O({0, 0}, {0.06f, 0.02f}, 0.0f);
  BlobRejection rej;
  EXPECT_TRUE(PassesShapeRule(cv::RotatedRect({1, 1}, {0.021f, 0.058f}, 30.0f), rect_O, params, &rej));
  EXPECT_FALSE(PassesShapeRule(cv::RotatedRect({1, 1}, {0.04f, 0.04f}, 0.0f), rect_O, params, &rej));
  EXPECT_EQ(rej.reason, BlobRejectionReason::kShapeMismatch);
}

TEST(DetectionVerdict, AgreementRuleRejectsBelowMinIou) {
  const PlanarDetectionParams params;  // 0.80
  BlobRejection rej;
  EXPECT_TRUE(PassesAgreementRule(0.8, params, &rej));
  EXPECT_FALSE(PassesAgreementRule(0.79, params, &rej));
  EXPECT_EQ(rej.reason, BlobRejectionReason::kLowAgreement);
  EXPECT_DOUBLE_EQ(rej.iou, 0.79);
}

TEST(DetectionVerdict, RankAndLimitKeepsTheBestAndRejectsTheRestAsOverLimit) {
  PlanarDetectionResult result;
  for (double score : {0.85, 0.95, 0.90}) {
    PlanarDetection d;
    d.score = score;
    result.detections.push_back(d);
  }
  RankAndLimitDetections(2, &result);
  ASSERT_EQ(result.detections.size(), 2u);
  EXPECT_DOUBLE_EQ(result.detections[0].score, 0.95);
  EXPECT_DOUBLE_EQ(result.detections[1].score, 0.90);
  ASSERT_EQ(result.rejections.size(), 1u);
  EXPECT_EQ(result.rejections[0].reason, BlobRejectionReason::kOverLimit);
  EXPECT_DOUBLE_EQ(result.rejections[0].iou, 0.85);
  EXPECT_EQ(DetectionVerdict(result), ImageVerdict::kPartsFound);
  EXPECT_EQ(DetectionVerdict(PlanarDetectionResult{}), ImageVerdict::kNoPart);
}

}  // namespace
}  // namespace binpick
