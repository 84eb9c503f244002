#include "engine/recognition2d/foreground_threshold.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace binpick {

cv::Mat CoarseAreaMean(const cv::Mat& image, int k) {
  const cv::Size coarse_size(std::max(1, image.cols / k), std::max(1, image.rows / k));
  cv::Mat coarse;
  if (image.cols != coarse_size.width * k || image.rows != coarse_size.height * k || k * 255 > 65535) {
    cv::resize(image, coarse, coarse_size, 0, 0, cv::INTER_AREA);
    return coarse;
  }
  coarse.create(coarse_size, CV_8UC1);
  const float scale = 1.f / static_cast<float>(k * k);
  std::vector<uint16_t> column_sums(image.cols);
  for (int by = 0; by < coarse_size.height; ++by) {
    std::fill(column_sums.begin(), column_sums.end(), 0);
    for (int v = by * k; v < (by + 1) * k; ++v) {
      const uchar* row = image.ptr<uchar>(v);
      for (int u = 0; u < image.cols; ++u) column_sums[u] = static_cast<uint16_t>(column_sums[u] + row[u]);
    }
    uchar* out = coarse.ptr<uchar>(by);
    for (int bx = 0; bx < coarse_size.width; ++bx) {
      int sum = 0;
      for (int u = bx * k; u < (bx + 1) * k; ++u) sum += column_sums[u];
      out[bx] = cv::saturate_cast<uchar>(static_cast<float>(sum) * scale);
    }
  }
  return coarse;
}

namespace {

// The coarse background (1/16 scale, opened by a box larger than the part) and its range; `smooth` minus the
// background (offset 32 levels) when the range exceeds `uneven_illumination`.
cv::Mat FlattenIfUneven(const cv::Mat& smooth, double part_diameter_px, double uneven_illumination,
                        ForegroundMask* mask) {
  constexpr int kCoarse = 16;
  cv::Mat coarse = CoarseAreaMean(smooth, kCoarse), background;
  const int kernel = std::clamp(static_cast<int>(std::ceil(part_diameter_px / kCoarse)) + 1, 3, 31) | 1;
  cv::morphologyEx(coarse, background, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {kernel, kernel}),
                   cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  double bg_min = 0, bg_max = 0;
  cv::minMaxLoc(background, &bg_min, &bg_max);
  mask->illumination_unevenness = (bg_max - bg_min) / 255.0;
  if (!(mask->illumination_unevenness > uneven_illumination)) return smooth;
  cv::Mat bg_full, flattened;
  cv::resize(background, bg_full, smooth.size(), 0, 0, cv::INTER_LINEAR);
  cv::addWeighted(smooth, 1.0, bg_full, -1.0, 32.0, flattened);
  mask->background_flattened = true;
  return flattened;
}

}  // namespace

double OtsuThreshold(const GrayHistogram& hist) {
  double total = 0, sum = 0;
  for (int i = 0; i < 256; ++i) { total += hist[i]; sum += static_cast<double>(i) * hist[i]; }
  double w0 = 0, sum0 = 0, best = -1, best_t = 0;
  for (int t = 0; t < 255; ++t) {
    w0 += hist[t];
    sum0 += static_cast<double>(t) * hist[t];
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0) continue;
    const double m0 = sum0 / w0, m1 = (sum - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) { best = between; best_t = t; }
  }
  return best_t;
}

double MidpointLevel(double belt_level, double belt_sigma, double part_level) {
  return std::max(0.5 * (belt_level + part_level), belt_level + 4.0 * belt_sigma);
}

double NoiseAwareThreshold(const GrayHistogram& hist, double samples, double min_part_samples, bool* noise_aware,
                           double* belt_level_out, double* belt_sigma_out) {
  const double otsu = OtsuThreshold(hist);
  const int belt_level = HistogramPercentile(hist, samples, 0.5);
  const double sigma = std::max(0.5, (belt_level - HistogramPercentile(hist, samples, 0.1587)) * 1.0);
  if (belt_level_out != nullptr) *belt_level_out = belt_level;
  if (belt_sigma_out != nullptr) *belt_sigma_out = sigma;
  *noise_aware = false;
  const int from = static_cast<int>(std::ceil(std::max(otsu, belt_level + 6.0 * sigma)));
  double above = 0;
  for (int i = std::min(from, 256); i < 256; ++i) above += hist[i];
  if (!(above * 4 > min_part_samples)) return otsu;  // x4: the histogram is sub-sampled
  double acc = 0;
  int part_level = 255;
  for (int i = from; i < 256; ++i) {
    acc += hist[i];
    if (acc >= 0.5 * above) { part_level = i; break; }
  }
  *noise_aware = true;
  return MidpointLevel(belt_level, sigma, part_level);
}

cv::Mat SmoothForThreshold(const cv::Mat& normalised, const GrayStatistics& statistics, double blur_sigma_px) {
  if (!(blur_sigma_px > 0)) return normalised;
  // Noisy (dark, high-gain) images get more smoothing, up to 2 px.
  const double sigma_px = std::clamp(blur_sigma_px * statistics.noise_levels / (0.06 * statistics.contrast_levels),
                                     blur_sigma_px, std::max(blur_sigma_px, 2.0));
  // The kernel reaches 2 sigma: 5 taps at 1 px, 0.08 ms on a 640 x 400 ROI on one core, where 2.5 sigma (7 taps)
  // took 0.14 ms and picked no part more (binpick-eval-2d, docs/figures.md).
  const int ksize = 2 * static_cast<int>(std::ceil(2.0 * sigma_px)) + 1;
  cv::Mat smooth;
  cv::GaussianBlur(normalised, smooth, cv::Size(ksize, ksize), sigma_px, sigma_px, cv::BORDER_REPLICATE);
  return smooth;
}

ForegroundMask ThresholdForeground(const cv::Mat& normalised, const GrayStatistics& statistics,
                                   const PartImageScale& scale, const ForegroundThresholdParams& params) {
  ForegroundMask mask;
  const cv::Mat smooth = SmoothForThreshold(normalised, statistics, params.blur_sigma_px);
  const cv::Mat to_threshold = FlattenIfUneven(smooth, scale.part_diameter_px, params.uneven_illumination, &mask);
  // Every second pixel of every second row, into two histograms in turn (as MeasureGrayStatistics: neighbours of
  // equal level would otherwise wait on each other's increment), then summed.
  std::array<GrayHistogram, 2> hist_part{};
  for (int v = 0; v < to_threshold.rows; v += 2) {
    const uchar* row = to_threshold.ptr<uchar>(v);
    int u = 0;
    for (; u + 2 < to_threshold.cols; u += 4) {
      ++hist_part[0][row[u]];
      ++hist_part[1][row[u + 2]];
    }
    for (; u < to_threshold.cols; u += 2) ++hist_part[0][row[u]];
  }
  GrayHistogram hist{};
  for (int i = 0; i < 256; ++i) hist[i] = hist_part[0][i] + hist_part[1][i];
  const double min_part_samples = 0.05 * scale.part_area_m2 / (scale.m_per_px * scale.m_per_px);
  mask.threshold_level = NoiseAwareThreshold(hist, statistics.samples, min_part_samples, &mask.noise_aware_threshold,
                                             &mask.belt_level, &mask.belt_sigma);
  mask.levels = to_threshold;
  cv::threshold(to_threshold, mask.binary, mask.threshold_level, 255, cv::THRESH_BINARY);
  mask.foreground_fraction = cv::countNonZero(mask.binary) / static_cast<double>(normalised.total());
  return mask;
}

}  // namespace binpick
