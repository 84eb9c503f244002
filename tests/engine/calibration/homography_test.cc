#include "engine/calibration/homography.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace binpick {
namespace {

constexpr double kMm = 1e-3;

// Seed 001, Table III: image (pixel) -> robot (mm), as printed.
std::vector<PlanePointPair> TableIIIAsPrinted() {
  return {{{181, 140}, {403.2 * kMm, -118.2 * kMm}},   // upper left
          {{329, 127}, {401.3 * kMm, -16.1 * kMm}},    // upper right
          {{187, 233}, {509.8 * kMm, -188.2 * kMm}},   // bottom left
          {{336, 222}, {502.5 * kMm, -16.1 * kMm}}};   // bottom right
}

// Eq. (3) as the PDF transcript prints it, "[0.3275 1.2832 207.92271.2711 −0.0948 −425.36580.0006 0.0000 1.0000]":
// the row separators were lost, so "207.92271.2711" is 207.9227 | 1.2711 and "−425.36580.0006" is
// −425.3658 | 0.0006 (4 decimals each, like every other entry). Robot side in mm.
const cv::Matx33d kEq3_mm(0.3275, 1.2832, 207.9227,   //
                          1.2711, -0.0948, -425.3658,  //
                          0.0006, 0.0000, 1.0000);

cv::Point2d MapMm(const cv::Matx33d& M_mm, cv::Point2d p) {
  const cv::Vec3d q = M_mm * cv::Vec3d(p.x, p.y, 1);
  return {q[0] / q[2], q[1] / q[2]};
}

// H_WI (metres) -> the seed's M (mm).
cv::Matx33d ToMm(const cv::Matx33d& H_WI) {
  return cv::Matx33d(1e3, 0, 0, 0, 1e3, 0, 0, 0, 1) * H_WI;
}

TEST(Homography, TableIIIAsPrintedDoesNotGiveEq3) {
  absl::StatusOr<HomographyFit> fit = SolveHomography(TableIIIAsPrinted());
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_EQ(fit->method, "getPerspectiveTransform");
  const cv::Matx33d M = ToMm(fit->H_WI);
  // getPerspectiveTransform on Table III as printed: M ~ [0.0125 -0.6588 339.11; 0.4242 0.0119 -151.48;
  // -0.00000 -0.0027 1]: every entry differs from eq. (3), so no single misprint in eq. (3) explains it.
  EXPECT_NEAR(M(0, 0), 0.0125, 5e-4);
  EXPECT_NEAR(M(0, 1), -0.6588, 5e-4);
  EXPECT_NEAR(M(0, 2), 339.1077, 0.01);
  EXPECT_NEAR(M(1, 2), -151.4825, 0.01);
  EXPECT_NEAR(M(2, 1), -0.0027, 5e-5);
  for (int i = 0; i < 9; ++i) {
    if (i == 8 || i == 6) continue;  // m33 = 1 by normalisation; m31 rounds to 0.0000 vs 0.0006 (also differs)
    EXPECT_GT(std::abs(M.val[i] - kEq3_mm.val[i]), 0.1 * std::abs(kEq3_mm.val[i]) + 1e-3) << "entry " << i;
  }
  // Fig. 4's centre through this M: (413.76, 4.15) mm.
  const cv::Point2d fig4 = MapMm(M, {359, 143});
  EXPECT_NEAR(fig4.x, 413.756, 0.01);
  EXPECT_NEAR(fig4.y, 4.151, 0.01);
}

TEST(Homography, Eq3DisagreesWithTableIIIOnlyAtUpperLeftRobotY) {
  // Map Table III's pixels through printed eq. (3). 7 of the 8 robot coordinates agree within 2 mm (the
  // residue is the rounding of m31/m32 to 4 decimals: 0.0006 vs the true 0.000574, which changes w by ~1 %).
  // The 8th, the upper-left Y, is off by ~70 mm: eq. (3) gives -188.1 mm where Table III prints -118.2 mm.
  // So the inconsistent entry is Table III's upper-left robot Y: -118.2 is a transposed digit of -188.2
  // (the bottom-left corner, taught on the same board column, also reads Y = -188.2).
  const std::vector<PlanePointPair> table = TableIIIAsPrinted();
  int agreeing = 0;
  for (size_t i = 0; i < table.size(); ++i) {
    const cv::Point2d p = MapMm(kEq3_mm, table[i].p_I);
    const double dx = std::abs(p.x - table[i].p_W.x / kMm), dy = std::abs(p.y - table[i].p_W.y / kMm);
    agreeing += (dx < 2.0) + (dy < 2.0);
    if (i == 0) {
      EXPECT_NEAR(p.y, -188.14, 0.05);
      EXPECT_NEAR(dy, 69.94, 0.05);
      EXPECT_LT(dx, 0.2);
    } else {
      EXPECT_LT(dx, 2.0) << "pair " << i;
      EXPECT_LT(dy, 2.0) << "pair " << i;
    }
  }
  EXPECT_EQ(agreeing, 7);
}

TEST(Homography, CorrectedTableIIIReproducesEq3) {
  std::vector<PlanePointPair> table = TableIIIAsPrinted();
  table[0].p_W.y = -188.2 * kMm;
  absl::StatusOr<HomographyFit> fit = SolveHomography(table);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const cv::Matx33d M = ToMm(fit->H_WI);
  // getPerspectiveTransform gives [0.3293 1.2846 207.65; 1.2719 -0.0949 -425.62; 0.000578 0.000031 1].
  // Against eq. (3): rows 1-2 within 0.3 % / 0.3 mm, row 3 rounds to "0.0006 0.0000". The remaining small
  // differences in m11/m13/m23 are within what the 4-decimal rounding of row 3 lets vary: with m31 = 0.000574,
  // m32 = 0.000031 (both print as eq. (3)'s row 3), eq. (3)'s rows 1-2 map all four corners within 0.05 mm.
  const double tol[9] = {0.002, 0.002, 0.3, 0.001, 0.0005, 0.3, 0.00005, 0.00005, 1e-9};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(M.val[i], kEq3_mm.val[i], tol[i]) << "entry " << i;
  EXPECT_NEAR(M(2, 0), 0.000578, 1e-6);
  EXPECT_NEAR(M(2, 1), 0.000031, 1e-6);
  cv::Matx33d eq3_unrounded = kEq3_mm;
  eq3_unrounded(2, 0) = 0.000574;
  eq3_unrounded(2, 1) = 0.000031;
  for (const PlanePointPair& p : table) {
    EXPECT_LT(cv::norm(MapMm(eq3_unrounded, p.p_I) - p.p_W * (1 / kMm)), 0.05);
  }
  // Exact fit: residuals are numerically zero.
  for (double r : fit->residuals_m) EXPECT_LT(r, 1e-6);
  EXPECT_LT(fit->rms_m, 1e-6);
  // Fig. 4's centre (359, 143) px -> robot: (420.51, 14.37) mm through the corrected calibration,
  // (418.79, 14.32) mm through eq. (3) as printed (its rounded row 3 costs 1.7 mm here).
  absl::StatusOr<cv::Point2d> fig4_W = ApplyHomography(fit->H_WI, {359, 143});
  ASSERT_TRUE(fig4_W.ok());
  EXPECT_NEAR(fig4_W->x / kMm, 420.511, 0.01);
  EXPECT_NEAR(fig4_W->y / kMm, 14.371, 0.01);
  const cv::Point2d fig4_eq3 = MapMm(kEq3_mm, {359, 143});
  EXPECT_NEAR(fig4_eq3.x, 418.786, 0.01);
  EXPECT_NEAR(fig4_eq3.y, 14.318, 0.01);
}

TEST(Homography, MoreThanFourPairsUsesRansacAndFlagsTheOutlier) {
  const cv::Matx33d H_true(0.0003, 0.0012, 0.2, 0.0013, -0.0001, -0.4, 0.0006, 0.00003, 1.0);
  std::vector<PlanePointPair> pairs;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 4; ++j) {
      const cv::Point2d p_I(60 + 120 * i, 60 + 110 * j);
      pairs.push_back({p_I, *ApplyHomography(H_true, p_I)});
    }
  }
  pairs[7].p_W.x += 0.05;  // a 50 mm teaching mistake
  absl::StatusOr<HomographyFit> fit = SolveHomography(pairs);
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_EQ(fit->method, "findHomography-RANSAC");
  EXPECT_FALSE(fit->inliers[7]);
  EXPECT_NEAR(fit->residuals_m[7], 0.05, 0.001);
  EXPECT_LT(fit->rms_m, 1e-6);
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (i != 7) EXPECT_TRUE(fit->inliers[i]) << i;
  }
}

TEST(Homography, RejectsDegenerateSets) {
  std::vector<PlanePointPair> table = TableIIIAsPrinted();
  // Fewer than 4.
  std::vector<PlanePointPair> three(table.begin(), table.begin() + 3);
  absl::StatusOr<HomographyFit> fit = SolveHomography(three);
  EXPECT_EQ(fit.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(fit.status().message().find("at least 4"), std::string::npos);
  // 3 collinear pixels among 4.
  std::vector<PlanePointPair> collinear = table;
  collinear[2].p_I = {255, 133.5};  // on the line through the upper-left and upper-right pixels
  fit = SolveHomography(collinear);
  EXPECT_EQ(fit.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(fit.status().message().find("collinear"), std::string::npos) << fit.status();
  // 3 collinear robot points among 4.
  collinear = table;
  collinear[3].p_W = {0.5, -0.1161};
  collinear[1].p_W = {0.4, -0.1161};
  collinear[0].p_W = {0.3, -0.1161};
  EXPECT_EQ(SolveHomography(collinear).status().code(), absl::StatusCode::kInvalidArgument);
  // NaN.
  std::vector<PlanePointPair> nan = table;
  nan[1].p_W.x = std::numeric_limits<double>::quiet_NaN();
  fit = SolveHomography(nan);
  EXPECT_EQ(fit.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(fit.status().message().find("NaN"), std::string::npos);
  // Duplicate pixel.
  std::vector<PlanePointPair> dup = table;
  dup.push_back(table[2]);
  dup.back().p_W.x += 0.01;
  fit = SolveHomography(dup);
  EXPECT_EQ(fit.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(fit.status().message().find("same pixel"), std::string::npos);
  // All collinear among many.
  std::vector<PlanePointPair> line;
  for (int i = 0; i < 6; ++i) line.push_back({{10.0 * i, 5.0 * i}, {0.01 * i, 0.02 * i + 0.001 * (i % 2)}});
  EXPECT_EQ(SolveHomography(line).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Homography, MapsImagePoseThroughPerspectiveAndBack) {
  std::vector<PlanePointPair> table = TableIIIAsPrinted();
  table[0].p_W.y = -188.2 * kMm;
  const cv::Matx33d H_WI = SolveHomography(table)->H_WI;
  // Fig. 4: centre (359, 143), 64.65 deg anticlockwise = -64.65 deg in our clockwise-positive image convention.
  const ImagePose2d pose_I{{359, 143}, -64.65 * M_PI / 180};
  absl::StatusOr<PlanePose2d> pose_W = MapImagePoseToPlane(H_WI, pose_I);
  ASSERT_TRUE(pose_W.ok());
  EXPECT_NEAR(pose_W->x_m / kMm, 420.511, 0.01);
  EXPECT_NEAR(pose_W->y_m / kMm, 14.371, 0.01);
  // The direction is the image direction re-expressed in the robot plane: check against a far probe point.
  const cv::Point2d far_I = pose_I.p_I + 50.0 * cv::Point2d(std::cos(pose_I.angle_rad), std::sin(pose_I.angle_rad));
  const cv::Point2d far_W = *ApplyHomography(H_WI, far_I);
  EXPECT_NEAR(pose_W->yaw_rad, std::atan2(far_W.y - pose_W->y_m, far_W.x - pose_W->x_m), 1e-9);
  absl::StatusOr<ImagePose2d> back = MapPlanePoseToImage(H_WI, *pose_W);
  ASSERT_TRUE(back.ok());
  EXPECT_NEAR(back->p_I.x, 359, 1e-6);
  EXPECT_NEAR(back->p_I.y, 143, 1e-6);
  EXPECT_NEAR(WrapAngle(back->angle_rad - pose_I.angle_rad), 0.0, 1e-6);
}

TEST(Homography, SolvesFromCheckerboardImage) {
  // A 9 x 6 inner-corner board with 20 mm squares on the robot plane, seen through a known perspective.
  const cv::Size inner(9, 6);
  const double square = 0.020;
  const cv::Matx33d H_WI_true(0.00030, 0.00125, 0.2076, 0.00127, -0.00009, -0.4256, 0.00058, 0.00003, 1.0);
  const cv::Matx33d H_IW = H_WI_true.inv();
  // Board frame P: corner (i, j) at p_W = origin + i * square * ex + j * square * ey.
  const cv::Point2d origin_W(0.43, -0.13), ex(0, 1), ey(1, 0);
  const int ppm = 4000;  // board render resolution, px per metre
  const cv::Size board_px((inner.width + 1) * square * ppm, (inner.height + 1) * square * ppm);
  cv::Mat board(board_px, CV_8UC1);
  for (int v = 0; v < board.rows; ++v) {
    for (int u = 0; u < board.cols; ++u) {
      const int i = static_cast<int>(u / (square * ppm)), j = static_cast<int>(v / (square * ppm));
      board.at<uchar>(v, u) = ((i + j) % 2) ? 230 : 25;
    }
  }
  // Board px b -> board metres -> W -> image: a homography image <- board.
  const double s = 1.0 / ppm;
  const cv::Point2d o = origin_W - square * (ex + ey);  // board px (0, 0) is the outer square corner
  const cv::Matx33d W_from_board(ex.x * s, ey.x * s, o.x, ex.y * s, ey.y * s, o.y, 0, 0, 1);
  const cv::Matx33d image_from_board = H_IW * W_from_board;
  cv::Mat gray;
  cv::warpPerspective(board, gray, cv::Mat(image_from_board), cv::Size(640, 480), cv::INTER_AREA,
                      cv::BORDER_CONSTANT, cv::Scalar(128));
  // The 4 outer inner corners, sorted as they appear in the image (UL, UR, BL, BR).
  std::vector<cv::Point2d> extremes_W = {origin_W, origin_W + 8 * square * ex, origin_W + 5 * square * ey,
                                         origin_W + 8 * square * ex + 5 * square * ey};
  std::vector<std::pair<cv::Point2d, cv::Point2d>> by_image;
  for (const cv::Point2d& p_W : extremes_W) by_image.emplace_back(*ApplyHomography(H_IW, p_W), p_W);
  std::array<cv::Point2d, 4> taught;
  const auto pick = [&](auto score) {
    return std::max_element(by_image.begin(), by_image.end(),
                            [&](const auto& a, const auto& b) { return score(a.first) < score(b.first); })->second;
  };
  taught[0] = pick([](cv::Point2d p) { return -(p.x + p.y); });
  taught[1] = pick([](cv::Point2d p) { return p.x - p.y; });
  taught[2] = pick([](cv::Point2d p) { return -(p.x - p.y); });
  taught[3] = pick([](cv::Point2d p) { return p.x + p.y; });
  absl::StatusOr<HomographyFit> fit = SolveHomographyFromCheckerboard(gray, inner, taught, square);
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_EQ(fit->residuals_m.size(), 54u);
  EXPECT_LT(fit->rms_m, 0.0005);
  for (const cv::Point2d p_I : {cv::Point2d(250, 150), cv::Point2d(300, 200), cv::Point2d(200, 230)}) {
    EXPECT_LT(cv::norm(*ApplyHomography(fit->H_WI, p_I) - *ApplyHomography(H_WI_true, p_I)), 0.0005);
  }
  // Wrong square size is caught; a blank image finds no board; colour input is rejected.
  EXPECT_EQ(SolveHomographyFromCheckerboard(gray, inner, taught, 0.030).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SolveHomographyFromCheckerboard(cv::Mat(480, 640, CV_8UC1, cv::Scalar(100)), inner, taught).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SolveHomographyFromCheckerboard(cv::Mat(480, 640, CV_8UC3), inner, taught).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SolveHomographyFromCheckerboard(cv::Mat(), inner, taught).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(Homography, LocalMetresPerPixelIsTheScaleOfAScaleHomographyAndShrinksTowardsTheHorizon) {
  const cv::Matx33d H_WI(0.002, 0, 0, 0, 0.002, 0, 0, 0, 1);
  absl::StatusOr<double> scale = LocalMetresPerPixel(H_WI, cv::Point2d(320, 240));
  ASSERT_TRUE(scale.ok()) << scale.status();
  EXPECT_NEAR(*scale, 0.002, 1e-15);
  // A tilted camera: w = 1 + 0.001 v, so a pixel covers more of the plane near v = 0 than further down.
  const cv::Matx33d H_tilted(0.002, 0, 0, 0, 0.002, 0, 0, 0.001, 1);
  absl::StatusOr<double> near_top = LocalMetresPerPixel(H_tilted, cv::Point2d(320, 10));
  absl::StatusOr<double> lower = LocalMetresPerPixel(H_tilted, cv::Point2d(320, 400));
  ASSERT_TRUE(near_top.ok() && lower.ok());
  EXPECT_GT(*near_top, *lower);
  EXPECT_FALSE(LocalMetresPerPixel(H_tilted, cv::Point2d(320, -1000)).ok());  // on the horizon line
}

}  // namespace
}  // namespace binpick
