#pragma once
// Stage 3 of the 2D detector: blobs. The outer contours of the foreground mask with their holes (OpenCV's
// two-level hierarchy), and one blob's region mapped into the robot plane W through H_WI (so that perspective
// does not distort its area, centroid or rectangle). Free functions; thread-safe; deterministic.

#include <vector>

#include <opencv2/core.hpp>

namespace binpick {

// The contours of a binary mask in its own px (RETR_CCOMP: outer boundaries and, one level down, their holes;
// every boundary pixel, CHAIN_APPROX_NONE). hierarchy[i] = (next, previous, first child, parent) as in OpenCV.
struct BlobContours {
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  // True when contour i is a hole (it has a parent outer contour).
  bool is_hole(size_t i) const { return hierarchy[i][3] >= 0; }
};

// Contours of `binary` (CV_8UC1, non-zero = foreground).
BlobContours FindBlobContours(const cv::Mat& binary);

// One blob in the robot plane: its outer ring first, then the holes kept, each ring a polygon in W (metres).
struct PlanarBlob {
  std::vector<std::vector<cv::Point2d>> rings_W;
  std::vector<std::vector<cv::Point2f>> rings_Wf;  // the same rings in float (OpenCV's moments, minAreaRect)
  double area_m2 = 0.0;                            // outer ring minus holes
  cv::Point2d centroid_W;                          // of the region, metres
};

// The blob of outer contour `outer`: its rings mapped to W (contour px + roi_offset_I through H_WI), holes of more
// than min_hole_area_px (in the contour's px) kept, area and centroid of the region in W.
PlanarBlob BlobInPlane(const BlobContours& contours, int outer, const cv::Point2d& roi_offset_I,
                       const cv::Matx33d& H_WI, double min_hole_area_px);

// Centroid and area (metres) of a region given its outer ring and holes (polygons in W).
void RegionMoments(const std::vector<std::vector<cv::Point2f>>& rings, double* area, cv::Point2d* centroid);

}  // namespace binpick
