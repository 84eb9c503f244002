// The 2D footprint check's pixel count (engine/pick/belt_gripper_footprint.h) on a hand-made mask: the image is
// 1 mm per px (H_WI a pure scale), the footprint a 10 mm square at the TCP, X_WT a plain translation.
#include <vector>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "engine/pick/belt_gripper_footprint.h"

namespace binpick {
namespace {

constexpr double kMmPerPx = 1e-3;

std::vector<cv::Point2d> SquareW(double x0_mm, double y0_mm, double x1_mm, double y1_mm) {
  return {{x0_mm * kMmPerPx, y0_mm * kMmPerPx},
          {x1_mm * kMmPerPx, y0_mm * kMmPerPx},
          {x1_mm * kMmPerPx, y1_mm * kMmPerPx},
          {x0_mm * kMmPerPx, y1_mm * kMmPerPx}};
}

struct Scene {
  cv::Matx33d H_WI{kMmPerPx, 0, 0, 0, kMmPerPx, 0, 0, 0, 1};
  cv::Rect roi{0, 0, 80, 60};
  cv::Mat foreground = cv::Mat::zeros(60, 80, CV_8UC1);
  std::vector<cv::Point2d> footprint_T = SquareW(-5, -5, 5, 5);
  Eigen::Isometry3d X_WT = Eigen::Isometry3d(Eigen::Translation3d(25 * kMmPerPx, 25 * kMmPerPx, 0));  // px 20..30
  std::vector<cv::Point2d> own_W = SquareW(2, 40, 12, 50);  // the grasped part, well away from the footprint
};

// A neighbour whose outline starts 4 px beyond the footprint (2 px beyond its grown box), and whose rim (the
// threshold's blurred edge, foreground within the 2 px margin outside the posed outline) reaches the grown
// footprint: the rim is the neighbour's, checked by its outline's distance, not a foreign object. Drawn only inside
// the footprint's box, the neighbour's margin was missing at the box's edge and its rim counted 11 px (>= 4, the
// grasp refused: seed 836's 3.10 mm gap).
TEST(BeltGripperFootprint, ANeighboursRimJustBeyondTheFootprintsBoxIsItsMarginNotForeignForeground) {
  Scene s;
  const std::vector<cv::Point2d> neighbour_W = SquareW(34, 20, 50, 30);
  s.foreground(cv::Rect(32, 20, 19, 11)).setTo(255);  // the neighbour, x 34..50, with its 2 px rim at x 32..33
  s.foreground(cv::Rect(2, 40, 11, 11)).setTo(255);   // the grasped part
  const FootprintHit hit =
      FootprintForeground(s.footprint_T, s.X_WT, s.own_W, s.foreground, s.roi, s.H_WI, 2, 2, {neighbour_W});
  EXPECT_EQ(hit.foreground_px, 0);
}

// The same rim without a neighbour's outline to claim it (an object the detector did not take for a part) counts.
TEST(BeltGripperFootprint, ForegroundNoPartClaimsIsCountedUnderTheGrownFootprint) {
  Scene s;
  s.foreground(cv::Rect(32, 20, 19, 11)).setTo(255);
  const FootprintHit hit = FootprintForeground(s.footprint_T, s.X_WT, s.own_W, s.foreground, s.roi, s.H_WI, 2, 2, {});
  EXPECT_EQ(hit.foreground_px, 11);  // column x = 32, rows 20..30: the footprint grown by 2 px reaches it
}

// The grasped part's own rim, its outline just beyond the box, is its own margin too.
TEST(BeltGripperFootprint, TheGraspedPartsOwnRimJustBeyondTheBoxIsNotCounted) {
  Scene s;
  s.own_W = SquareW(34, 20, 50, 30);
  s.foreground(cv::Rect(32, 20, 19, 11)).setTo(255);
  const FootprintHit hit = FootprintForeground(s.footprint_T, s.X_WT, s.own_W, s.foreground, s.roi, s.H_WI, 2, 2, {});
  EXPECT_EQ(hit.foreground_px, 0);
}

}  // namespace
}  // namespace binpick
