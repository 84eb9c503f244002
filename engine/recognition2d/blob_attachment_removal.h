#pragma once
// Debris on a part (issue 17): specks, threads and small reflections touching a part join its blob and change its
// area, rectangle and outline. They are cut off by a morphological opening relative to the part's size: the blob
// (alone, in its bounding box) is opened by a disc of radius_px (set from the part's half thickness, so the part
// itself survives the opening whole), and then the blob's pixels within reach_px of the opened region are given
// back, which restores the part's convex corners (rounded by at most (sqrt 2 - 1) radius_px) but not an
// attachment sticking out further than reach_px. A blob the opening does not change is left as it is (no new
// contours). Free function; thread-safe; deterministic.

#include <vector>

#include <opencv2/core.hpp>

#include "engine/recognition2d/planar_blob.h"

namespace binpick {

struct CleanedBlob {
  bool changed = false;    // false: nothing was cut; `contours` is empty, use the blob as found
  BlobContours contours;   // the pieces left, in px of the crop at `offset`
  cv::Point offset;        // top-left of the crop in the mask's px
  int removed_px = 0;      // pixels cut off
};

// The attachments of the blob with outer contour `outer` (px of `binary`, CV_8UC1) cut off as described above.
// radius_px >= 1 (smaller: nothing is done), reach_px >= 1.
CleanedBlob RemoveBlobAttachments(const cv::Mat& binary, const std::vector<cv::Point>& outer, int radius_px,
                                  int reach_px);

// The reach that restores a convex right-angle corner after an opening of radius_px: ceil((sqrt 2 - 1) r + 0.5).
int AttachmentReachPx(int radius_px);

}  // namespace binpick
