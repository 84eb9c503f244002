#include "engine/recognition2d/contrast_normalisation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

namespace binpick {

int HistogramPercentile(const GrayHistogram& histogram, double total, double f) {
  double acc = 0;
  for (int i = 0; i < 256; ++i) {
    acc += histogram[i];
    if (acc >= f * total) return i;
  }
  return 255;
}

GrayStatistics MeasureGrayStatistics(const cv::Mat& image) {
  GrayStatistics stats;
  GrayHistogram diff_hist{};
  // Two histograms of each kind filled in turn and summed: consecutive samples of equal level would otherwise wait
  // on each other's increment (the counts are the same).
  std::array<GrayHistogram, 2> level_part{}, diff_part{};
  for (int v = 0; v < image.rows; v += 2) {
    const uchar* row = image.ptr<uchar>(v);
    int u = 0;
    for (; u + 2 < image.cols; u += 4) {
      ++level_part[0][row[u]];
      ++level_part[1][row[u + 2]];
    }
    for (; u < image.cols; u += 2) ++level_part[0][row[u]];
    const int samples_in_row = (image.cols + 1) / 2;  // every second column
    stats.samples += samples_in_row;
    if (v % 4 == 0) {
      int w = 1;
      for (; w + 1 < image.cols; w += 2) {
        ++diff_part[0][std::abs(row[w] - row[w - 1])];
        ++diff_part[1][std::abs(row[w + 1] - row[w])];
      }
      for (; w < image.cols; ++w) ++diff_part[0][std::abs(row[w] - row[w - 1])];
    }
  }
  for (int i = 0; i < 256; ++i) {
    stats.histogram[i] += level_part[0][i] + level_part[1][i];
    diff_hist[i] = diff_part[0][i] + diff_part[1][i];
  }
  double sum = 0;
  for (int i = 0; i < 256; ++i) sum += static_cast<double>(i) * stats.histogram[i];
  stats.mean_level = sum / stats.samples;
  stats.p1_level = HistogramPercentile(stats.histogram, stats.samples, 0.01);
  stats.p99_level = HistogramPercentile(stats.histogram, stats.samples, 0.99);
  stats.p0_1_level = HistogramPercentile(stats.histogram, stats.samples, 0.001);
  stats.p99_9_level = HistogramPercentile(stats.histogram, stats.samples, 0.999);
  stats.contrast_levels = stats.p99_level - stats.p1_level;
  double diff_total = 0;
  for (int c : diff_hist) diff_total += c;
  stats.noise_levels = 1.4826 * HistogramPercentile(diff_hist, diff_total, 0.5) / std::sqrt(2.0);
  return stats;
}

cv::Mat NormaliseContrast(const cv::Mat& image, const GrayStatistics& statistics, bool part_brighter_than_background) {
  const int lo = part_brighter_than_background ? statistics.p1_level : statistics.p0_1_level;
  const int hi = part_brighter_than_background ? statistics.p99_9_level : statistics.p99_level;
  cv::Mat lut(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i) {
    const double x = std::clamp((i - lo) * 255.0 / (hi - lo), 0.0, 255.0);
    lut.at<uchar>(i) = cv::saturate_cast<uchar>(part_brighter_than_background ? x : 255.0 - x);
  }
  cv::Mat normalised;
  cv::LUT(image, lut, normalised);
  return normalised;
}

}  // namespace binpick
