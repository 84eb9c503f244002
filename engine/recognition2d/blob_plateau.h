#pragma once
// Glare or part? A lamp's reflection on the belt can form a blob as large as a part, but its brightness is a
// smooth bump: thresholded, a Gaussian bump has only 52..56 % of its pixels above the midpoint between its 5th
// and 75th percentile levels, whatever its height. A flat part is a plateau with a blurred rim: 68..90 % of its
// pixels lie above that midpoint (measured on the synthetic belt; the 75th percentile, not a higher one, because
// specular glints on the part cover up to a fifth of it). The plateau fraction tells them apart, on the raw image
// (the contrast stretch clips the brightest percent, which can flatten a glare's top). Free function;
// thread-safe.

#include <vector>

#include <opencv2/core.hpp>

namespace binpick {

// Blobs whose plateau fraction is below this are glare, not part-like.
inline constexpr double kMinPlateauFraction = 0.62;
// Not separable so far: a part cut by the image border, where vignetting and a one-sided lamp make its level
// slope across it, measured 0.47, as low as glare touching the border (0.46..0.53): it is taken for glare.

// The fraction of the blob's pixels (outer contour `contour`, px of `gray` after adding `offset`) whose level lies
// above the midpoint of the blob's 5th and 75th percentile levels. gray: CV_8UC1, the part bright when
// part_brighter (else inverted here).
// *p75_level (optional): the blob's 75th percentile level (part bright), for its contrast against the belt.
double BlobPlateauFraction(const cv::Mat& gray, const std::vector<cv::Point>& contour, const cv::Point& offset,
                           bool part_brighter, int* p75_level = nullptr);

}  // namespace binpick
