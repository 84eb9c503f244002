#pragma once
// Stage 1 of the 2D detector: gray-level statistics of the ROI (mean, p1..p99 contrast, pixel noise) and the
// contrast stretch that maps p1..p99 onto 0..255 with the part bright. Statistics are taken on every 2nd pixel of
// every 2nd row (4x cheaper, the same percentiles to within a level), the noise on horizontal neighbour
// differences of every 4th row. Free functions; thread-safe; deterministic.

#include <array>

#include <opencv2/core.hpp>

namespace binpick {

// A 256-bin gray-level histogram.
using GrayHistogram = std::array<int, 256>;

struct GrayStatistics {
  GrayHistogram histogram{};     // of the sub-sampled pixels
  double samples = 0.0;          // pixels counted in `histogram` (the sub-sample grid of the ROI)
  int p1_level = 0;              // 1st and 99th percentile, gray levels
  int p99_level = 0;
  int p0_1_level = 0;            // 0.1th and 99.9th percentile: the stretch's anchor on the part's side
  int p99_9_level = 0;
  double mean_level = 0.0;       // 0..255
  double contrast_levels = 0.0;  // p99 - p1
  double noise_levels = 0.0;     // robust pixel-noise sigma (median absolute neighbour difference), gray levels
};

// The smallest level whose cumulative count reaches fraction f of `total` (255 when none does).
int HistogramPercentile(const GrayHistogram& histogram, double total, double f);

// Statistics of `image` (CV_8UC1, at least 1 x 1 px).
GrayStatistics MeasureGrayStatistics(const cv::Mat& image);

// `image` (CV_8UC1) with p1..p99.9 of `statistics` stretched onto 0..255 (clamped; p0.1..p99 when the part is
// darker than the background, and then inverted), so that the part is bright. The part's side is anchored at the
// 0.1 % level, not 1 %: a single small part (far from the camera) covers less than 1 % of the ROI, and a stretch
// to p99 clipped its plateau, put the threshold's midpoint below the part's true one and grew its blob by the
// blurred rim (1.2 times the part: an unknown object, the last part of a soak's belt). Needs p99_level > p1_level.
cv::Mat NormaliseContrast(const cv::Mat& image, const GrayStatistics& statistics, bool part_brighter_than_background);

}  // namespace binpick
