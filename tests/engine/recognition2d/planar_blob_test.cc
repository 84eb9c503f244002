#include "engine/recognition2d/planar_blob.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "engine/recognition2d/planar_part_detector.h"

namespace binpick {
namespace {

// A 40 x 40 px square at (10, 10) with a 20 x 20 px hole at (20, 20), and a 10 x 10 px square at (70, 70).
cv::Mat RingAndSquare() {
  cv::Mat binary = cv::Mat::zeros(100, 100, CV_8UC1);
  binary(cv::Rect(10, 10, 40, 40)).setTo(255);
  binary(cv::Rect(20, 20, 20, 20)).setTo(0);
  binary(cv::Rect(70, 70, 10, 10)).setTo(255);
  return binary;
}

TEST(PlanarBlob, FindsOuterContoursWithTheirHoles) {
  const BlobContours blobs = FindBlobContours(RingAndSquare());
  ASSERT_EQ(blobs.contours.size(), 3u);
  int outer = 0, holes = 0;
  for (size_t i = 0; i < blobs.contours.size(); ++i) {
    if (blobs.is_hole(i)) {
      ++holes;
      EXPECT_FALSE(blobs.is_hole(blobs.hierarchy[i][3]));  // its parent is an outer contour
    } else {
      ++outer;
    }
  }
  EXPECT_EQ(outer, 2);
  EXPECT_EQ(holes, 1);
}

TEST(PlanarBlob, MeasuresTheRegionInMetresWithoutItsHole) {
  const BlobContours blobs = FindBlobContours(RingAndSquare());
  int ring = -1;
  for (size_t i = 0; i < blobs.contours.size(); ++i) {
    if (!blobs.is_hole(i) && blobs.hierarchy[i][2] >= 0) ring = static_cast<int>(i);
  }
  ASSERT_GE(ring, 0);
  // Contours run through the boundary pixels' centres: the outer ring spans 39 px; the hole's ring spans 21 px and,
  // traced 8-connected around the hole, cuts its 4 corners (half a pixel each). Rings in W are float.
  const cv::Point2d offset_I(100, 50);
  const PlanarBlob blob = BlobInPlane(blobs, ring, offset_I, ScaleHomography(0.001), 10.0);
  ASSERT_EQ(blob.rings_W.size(), 2u);
  EXPECT_NEAR(blob.area_m2, (39.0 * 39.0 - (21.0 * 21.0 - 2.0)) * 1e-6, 1e-9);
  EXPECT_NEAR(blob.centroid_W.x, (100 + 29.5) * 0.001, 1e-7);
  EXPECT_NEAR(blob.centroid_W.y, (50 + 29.5) * 0.001, 1e-7);
  // A hole below the minimum area is part of the blob.
  const PlanarBlob filled = BlobInPlane(blobs, ring, offset_I, ScaleHomography(0.001), 1000.0);
  EXPECT_EQ(filled.rings_W.size(), 1u);
  EXPECT_NEAR(filled.area_m2, 39.0 * 39.0 * 1e-6, 1e-9);
}

TEST(PlanarBlob, RegionMomentsSubtractHoles) {
  const std::vector<std::vector<cv::Point2f>> rings = {{{0, 0}, {4, 0}, {4, 2}, {0, 2}},
                                                       {{3, 0.5}, {3.5, 0.5}, {3.5, 1.5}, {3, 1.5}}};
  double area = 0;
  cv::Point2d centroid;
  RegionMoments(rings, &area, &centroid);
  EXPECT_NEAR(area, 8.0 - 0.5, 1e-6);
  EXPECT_NEAR(centroid.x, (8.0 * 2.0 - 0.5 * 3.25) / 7.5, 1e-6);
  EXPECT_NEAR(centroid.y, 1.0, 1e-6);
}

}  // namespace
}  // namespace binpick
