#include "engine/recognition2d/contrast_normalisation.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

// 64 x 64 px: the left half at level `left`, the right half at `right`.
cv::Mat TwoLevelImage(int left, int right) {
  cv::Mat image(64, 64, CV_8UC1, cv::Scalar(left));
  image(cv::Rect(32, 0, 32, 64)).setTo(right);
  return image;
}

TEST(ContrastNormalisation, HistogramPercentileReturnsTheFirstLevelReachingTheFraction) {
  GrayHistogram histogram{};
  histogram[10] = 30;
  histogram[20] = 70;
  EXPECT_EQ(HistogramPercentile(histogram, 100, 0.01), 10);
  EXPECT_EQ(HistogramPercentile(histogram, 100, 0.30), 10);
  EXPECT_EQ(HistogramPercentile(histogram, 100, 0.31), 20);
  EXPECT_EQ(HistogramPercentile(histogram, 200, 0.9), 255);  // never reached
}

TEST(ContrastNormalisation, MeasuresMeanContrastAndNoiseOnEverySecondPixel) {
  const GrayStatistics stats = MeasureGrayStatistics(TwoLevelImage(50, 200));
  EXPECT_DOUBLE_EQ(stats.samples, 32.0 * 32.0);  // every 2nd pixel of every 2nd row
  EXPECT_DOUBLE_EQ(stats.mean_level, 125.0);
  EXPECT_EQ(stats.p1_level, 50);
  EXPECT_EQ(stats.p99_level, 200);
  EXPECT_DOUBLE_EQ(stats.contrast_levels, 150.0);
  EXPECT_DOUBLE_EQ(stats.noise_levels, 0.0);  // one step per row: the median neighbour difference is 0
}

TEST(ContrastNormalisation, NoiseIsTheRobustSigmaOfNeighbourDifferences) {
  cv::Mat image(64, 64, CV_8UC1);
  for (int v = 0; v < 64; ++v) {
    for (int u = 0; u < 64; ++u) image.at<uchar>(v, u) = static_cast<uchar>(100 + ((u % 2) ? 10 : 0));
  }
  const GrayStatistics stats = MeasureGrayStatistics(image);
  EXPECT_NEAR(stats.noise_levels, 1.4826 * 10 / std::sqrt(2.0), 1e-12);
}

TEST(ContrastNormalisation, StretchesP1ToBlackAndP99ToWhiteAndInvertsForDarkParts) {
  const cv::Mat image = TwoLevelImage(50, 200);
  const GrayStatistics stats = MeasureGrayStatistics(image);
  const cv::Mat bright = NormaliseContrast(image, stats, true);
  EXPECT_EQ(bright.at<uchar>(10, 5), 0);
  EXPECT_EQ(bright.at<uchar>(10, 60), 255);
  const cv::Mat dark = NormaliseContrast(image, stats, false);
  EXPECT_EQ(dark.at<uchar>(10, 5), 255);
  EXPECT_EQ(dark.at<uchar>(10, 60), 0);
}

}  // namespace
}  // namespace binpick
