#pragma once
// Stage 2 of the 2D detector: the threshold chosen for this image. The contrast-normalised ROI (part bright) is
// smoothed (more where the image is noisy), flattened when its coarse background is uneven (a morphological
// opening at 1/16 scale, larger than the part, subtracted), and thresholded at Otsu's level or, where the parts
// cover a small fraction of a noisy ROI, at the noise-aware level below. Free functions; thread-safe;
// deterministic.
//
// Noise-aware level: Otsu is biased towards the dominant class when the parts cover a small fraction of a noisy
// ROI (a dark night image): its threshold drops into the belt's noise. So take the belt level b (median: parts
// cover less than half the ROI), the smoothed noise sigma (from the lower half of the belt histogram), the part
// level f (median of the pixels above both Otsu's threshold and b + 6 sigma), and threshold at the midpoint of b
// and f (an unbiased edge position on a blurred step), never closer than 4 sigma to the belt. Otsu alone is kept
// where no such part level exists (fewer such pixels than 5 % of one part).

#include <opencv2/core.hpp>

#include "engine/recognition2d/contrast_normalisation.h"

namespace binpick {

// The part's size in the image, at the ROI centre.
struct PartImageScale {
  double m_per_px = 0.0;          // local image scale, metres per px (from the image -> plane homography)
  double part_area_m2 = 0.0;      // template silhouette area
  double part_diameter_px = 0.0;  // template rectangle diagonal, px
};

// The threshold's inputs that come from PlanarDetectionParams.
struct ForegroundThresholdParams {
  double blur_sigma_px = 1.0;         // Gaussian pre-smoothing, px (0 = none)
  double uneven_illumination = 0.12;  // background range / 255 above this -> flatten before thresholding
};

struct ForegroundMask {
  cv::Mat binary;                         // CV_8UC1, 255 = part (above the threshold)
  double illumination_unevenness = 0.0;   // range of the coarse background / 255 (0 = flat)
  bool background_flattened = false;
  double threshold_level = 0.0;           // on the smoothed (and flattened) image, 0..255
  bool noise_aware_threshold = false;     // the noise-aware level (true) or plain Otsu (false)
  double foreground_fraction = 0.0;       // of the ROI pixels
  // What the level was chosen from, for the per-blob levels (engine/recognition2d/blob_own_threshold.h): the
  // image that was thresholded (smoothed, and flattened when uneven), its belt level and noise sigma.
  cv::Mat levels;
  double belt_level = 0.0;
  double belt_sigma = 0.0;
};

// The noise-aware level of a part of plateau level part_level on a belt of level belt_level and noise sigma
// belt_sigma: their midpoint, never closer than 4 sigma to the belt.
double MidpointLevel(double belt_level, double belt_sigma, double part_level);

// Otsu's threshold on a histogram (the level that maximises the between-class variance); pixels above it are
// foreground, as cv::threshold(THRESH_BINARY) with this value.
double OtsuThreshold(const GrayHistogram& histogram);

// The noise-aware level (see above) of a sub-sampled histogram with `samples` pixels, or Otsu's when no part
// level exists; *noise_aware says which. min_part_samples: 5 % of one part's pixels at full resolution.
// belt_level / belt_sigma (optional): the belt level and noise sigma it used.
double NoiseAwareThreshold(const GrayHistogram& histogram, double samples, double min_part_samples,
                           bool* noise_aware, double* belt_level = nullptr, double* belt_sigma = nullptr);

// cv::resize(image, INTER_AREA) to (cols / k, rows / k), bit for bit: when k divides both sides, the rounded mean
// of each k x k block (saturate_cast of its sum times 1.f / (k * k), as cv::resize rounds for an integer factor)
// made in one pass of 16-bit column sums (a third of cv::resize's time on a 640 x 400 ROI); cv::resize otherwise.
// image: CV_8UC1.
cv::Mat CoarseAreaMean(const cv::Mat& image, int k);

// The Gaussian pre-smoothing: sigma blur_sigma_px, raised with the noise-to-contrast ratio up to 2 px.
cv::Mat SmoothForThreshold(const cv::Mat& normalised, const GrayStatistics& statistics, double blur_sigma_px);

// Thresholds the normalised ROI (CV_8UC1). statistics: of the same ROI (its noise, contrast and sample count).
ForegroundMask ThresholdForeground(const cv::Mat& normalised, const GrayStatistics& statistics,
                                   const PartImageScale& scale, const ForegroundThresholdParams& params);

}  // namespace binpick
