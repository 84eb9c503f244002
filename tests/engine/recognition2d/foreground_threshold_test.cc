#include "engine/recognition2d/foreground_threshold.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace binpick {
namespace {

TEST(ForegroundThreshold, OtsuSplitsTwoLevelsBetweenThem) {
  GrayHistogram histogram{};
  histogram[50] = 500;
  histogram[200] = 100;
  const double t = OtsuThreshold(histogram);
  EXPECT_GE(t, 50.0);
  EXPECT_LT(t, 200.0);
}

// A dark, noisy belt (most pixels, level 20 with a 3-level spread) and a small bright part at 200.
GrayHistogram NoisyBeltWithSmallPart() {
  GrayHistogram histogram{};
  for (int d = -9; d <= 9; ++d) histogram[20 + d] = static_cast<int>(10000 * std::exp(-0.5 * d * d / 9.0));
  histogram[200] = 150;
  return histogram;
}

TEST(ForegroundThreshold, NoiseAwareLevelSitsMidwayBetweenBeltAndPart) {
  const GrayHistogram histogram = NoisyBeltWithSmallPart();
  double samples = 0;
  for (int c : histogram) samples += c;
  bool noise_aware = false;
  const double t = NoiseAwareThreshold(histogram, samples, 100.0, &noise_aware);
  EXPECT_TRUE(noise_aware);
  EXPECT_DOUBLE_EQ(t, 0.5 * (20 + 200));
}

TEST(ForegroundThreshold, NoiseAwareLevelFallsBackToOtsuWithoutEnoughPartPixels) {
  const GrayHistogram histogram = NoisyBeltWithSmallPart();
  double samples = 0;
  for (int c : histogram) samples += c;
  bool noise_aware = true;
  const double t = NoiseAwareThreshold(histogram, samples, 4.0 * 150 + 1, &noise_aware);
  EXPECT_FALSE(noise_aware);
  EXPECT_DOUBLE_EQ(t, OtsuThreshold(histogram));
}

TEST(ForegroundThreshold, SmoothingGrowsWithNoiseUpTo2Px) {
  cv::Mat impulse = cv::Mat::zeros(31, 31, CV_8UC1);
  impulse.at<uchar>(15, 15) = 255;
  GrayStatistics quiet, noisy;
  quiet.contrast_levels = noisy.contrast_levels = 200.0;
  quiet.noise_levels = 1.0;
  noisy.noise_levels = 100.0;
  const cv::Mat a = SmoothForThreshold(impulse, quiet, 1.0);
  const cv::Mat b = SmoothForThreshold(impulse, noisy, 1.0);
  EXPECT_GT(a.at<uchar>(15, 15), b.at<uchar>(15, 15));  // more spread: a lower peak
  EXPECT_EQ(b.at<uchar>(15, 22), 0);                    // 2 px sigma: nothing 7 px away after rounding
  EXPECT_EQ(cv::countNonZero(SmoothForThreshold(impulse, noisy, 0.0) != impulse), 0);  // 0 = no smoothing
}

// 320 x 240 px belt, a 40 x 40 px part at the centre; the belt brightens from left (0) to right (`ramp` levels).
cv::Mat BeltWithPart(int ramp) {
  cv::Mat image(240, 320, CV_8UC1);
  for (int u = 0; u < image.cols; ++u) {
    const int level = ramp * u / (image.cols - 1);  // whole grey levels
    image.col(u).setTo(level);
  }
  image(cv::Rect(140, 100, 40, 40)).setTo(255);
  return image;
}

TEST(ForegroundThreshold, FlattensAnUnevenBackgroundAndKeepsOnlyThePart) {
  const cv::Mat image = BeltWithPart(200);
  const GrayStatistics stats = MeasureGrayStatistics(image);
  const PartImageScale scale{0.001, 0.04 * 0.04, 40.0 * std::sqrt(2.0)};
  const ForegroundMask mask = ThresholdForeground(image, stats, scale, {});
  EXPECT_TRUE(mask.background_flattened);
  EXPECT_GT(mask.illumination_unevenness, 0.5);
  EXPECT_EQ(mask.binary.at<uchar>(120, 160), 255);  // the part
  EXPECT_EQ(mask.binary.at<uchar>(120, 310), 0);    // the bright end of the belt
  EXPECT_NEAR(mask.foreground_fraction, 1600.0 / (320 * 240), 0.01);
}

TEST(ForegroundThreshold, KeepsAnEvenBackgroundUnflattened) {
  const cv::Mat image = BeltWithPart(10);
  const ForegroundMask mask =
      ThresholdForeground(image, MeasureGrayStatistics(image), {0.001, 0.04 * 0.04, 40.0 * std::sqrt(2.0)}, {});
  EXPECT_FALSE(mask.background_flattened);
  EXPECT_EQ(mask.binary.at<uchar>(120, 160), 255);
  EXPECT_EQ(mask.binary.at<uchar>(120, 310), 0);
}

// The coarse background's block means are cv::resize's INTER_AREA bit for bit: on random levels (every rounding
// case of a 16 x 16 sum), on a view into a larger image, on sides 16 does not divide (cv::resize itself), at 8 x 8.
TEST(ForegroundThreshold, CoarseAreaMeanIsCvResizeAreaBitForBit) {
  cv::RNG rng(17);
  cv::Mat big(480, 656, CV_8UC1);
  rng.fill(big, cv::RNG::UNIFORM, 0, 256);
  const cv::Mat views[] = {big(cv::Rect(0, 40, 640, 400)), big(cv::Rect(8, 3, 640, 400)), big(cv::Rect(5, 7, 650, 401)),
                           big(cv::Rect(0, 0, 10, 10)), big};
  for (const cv::Mat& view : views) {
    for (int k : {16, 8}) {
      cv::Mat expected;
      cv::resize(view, expected, cv::Size(std::max(1, view.cols / k), std::max(1, view.rows / k)), 0, 0,
                 cv::INTER_AREA);
      const cv::Mat got = CoarseAreaMean(view, k);
      ASSERT_EQ(got.size(), expected.size()) << view.size() << " k " << k;
      EXPECT_EQ(cv::norm(got, expected, cv::NORM_INF), 0.0) << view.size() << " k " << k;
    }
  }
  // Every block sum ending in .5 after the division (sum % 256 == 128) rounds like cv::resize (half to even).
  cv::Mat halves(16, 16 * 256, CV_8UC1, cv::Scalar(0));
  for (int b = 0; b < 256; ++b) {
    halves(cv::Rect(16 * b, 0, 16, 16)).setTo(b);
    halves.at<uchar>(0, 16 * b) = static_cast<uchar>(std::min(255, b + 128));
  }
  cv::Mat expected;
  cv::resize(halves, expected, cv::Size(256, 1), 0, 0, cv::INTER_AREA);
  EXPECT_EQ(cv::norm(CoarseAreaMean(halves, 16), expected, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace binpick
