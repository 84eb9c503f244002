#pragma once
// Each blob at its own level (issue 17). The image's noise-aware level is the midpoint of the belt and the median
// level of all part pixels, so a part dimmer than the others (at the edge of the lamps' light, beside a brighter
// pair) is cut above its own midpoint: its blurred rim is lost unevenly, its blob shrinks (0.81-0.84 of the part)
// and its fitted pose turns by 1-2 deg. So every blob found at the image's level is segmented again, in its
// bounding box (padded), at the midpoint of the belt and its own median level (the same rule as the image's,
// engine/recognition2d/foreground_threshold.h); pixels of the other blobs (grown by a pixel) are kept out, and only
// the pieces that meet the blob are kept. A blob whose own level is within half a level of the image's is left as
// it is. Free function; thread-safe; deterministic.

#include <vector>

#include <opencv2/core.hpp>

#include "engine/recognition2d/foreground_threshold.h"

namespace binpick {

struct OwnLevelBlob {
  bool changed = false;  // false: the blob as found is used (`binary` empty)
  cv::Mat binary;        // CV_8UC1, the blob at its own level, px of the crop at `offset`
  cv::Point offset;      // top-left of the crop in the mask's px
  double level = 0.0;    // its own level (on mask.levels)
};

// The blob of outer contour `outer` (px of mask.binary) at its own level; pad_px: the crop's margin around its
// bounding box (how far its rim may grow). Unchanged when the image's level was not the noise-aware one.
OwnLevelBlob SegmentBlobAtOwnLevel(const ForegroundMask& mask, const std::vector<cv::Point>& outer, int pad_px);

}  // namespace binpick
