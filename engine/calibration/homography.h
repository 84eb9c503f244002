#pragma once
// Image -> robot-plane homography H_WI (seed 001, section III.C / Table III): maps a pixel of image frame I
// (u right, v down, px) to a point of the robot's work plane W (x, y, metres). Free functions on value types;
// thread-safe (no shared state).

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace binpick {

// One calibration correspondence: the same physical point seen in the image and taught with the robot.
struct PlanePointPair {
  cv::Point2d p_I;  // pixel, (u, v), px
  cv::Point2d p_W;  // robot work plane, (x, y), metres
};

struct HomographyParams {
  // RANSAC inlier threshold on the robot-plane reprojection error (metres); used only with more than 4 pairs.
  double ransac_threshold_m = 0.002;
  // Relative collinearity tolerance: a triple whose triangle area is below this times its longest side squared
  // counts as collinear (dimensionless).
  double collinear_tolerance = 1e-3;
};

// A solved image -> robot-plane homography with its quality figures.
struct HomographyFit {
  cv::Matx33d H_WI;                  // p_W ~ H_WI * (u, v, 1); rows 0-1 in metres; normalised so H_WI(2,2) = 1
  std::vector<double> residuals_m;   // per input pair: |H_WI(p_I) - p_W| (metres), same order as the input
  std::vector<bool> inliers;         // per input pair: used in the final fit (all true for exactly 4 pairs)
  double rms_m = 0.0;                // RMS of residuals_m over the inliers (metres)
  std::string method;                // "getPerspectiveTransform", "findHomography-RANSAC" or "checkerboard"
};

// Checks a point-pair set for a homography: at least 4 pairs, finite values, no duplicate pixel or robot point,
// and (for exactly 4) no 3 collinear in either plane; (for more than 4) not all collinear. InvalidArgument with
// a message naming the offending pairs otherwise.
absl::Status ValidatePlanePointPairs(const std::vector<PlanePointPair>& pairs,
                                     const HomographyParams& params = {});

// Solves H_WI from >= 4 pairs: exactly 4 -> cv::getPerspectiveTransform (exact), more -> cv::findHomography
// with RANSAC (threshold in metres) refined on the inliers. Residuals are per pair, in metres.
absl::StatusOr<HomographyFit> SolveHomography(const std::vector<PlanePointPair>& pairs,
                                              const HomographyParams& params = {});

// Solves H_WI from a checkerboard image. `inner_corners` = inner-corner grid size (columns, rows) as in
// cv::findChessboardCorners. `p_W_outer` = robot-plane coordinates (metres) of the 4 outermost inner corners as
// they appear in the image: {upper left, upper right, bottom left, bottom right} (the seed's Table III order).
// `square_size_m` > 0 checks the taught corners against the board geometry (5 % tolerance); 0 skips the check.
// All detected corners are used: their robot-plane positions follow from the board grid through the taught
// corners, then H_WI is the least-squares fit to every corner (residuals per corner, row-major in the image).
// InvalidArgument for an empty/non-8-bit image, a too-small grid or a board that is not found.
absl::StatusOr<HomographyFit> SolveHomographyFromCheckerboard(const cv::Mat& gray, cv::Size inner_corners,
                                                              const std::array<cv::Point2d, 4>& p_W_outer,
                                                              double square_size_m = 0.0);

// Applies a homography to a point: returns H(p) after the perspective division. InvalidArgument if the point
// maps to infinity (|w| tiny) or is not finite. Units: whatever H maps from/to.
absl::StatusOr<cv::Point2d> ApplyHomography(const cv::Matx33d& H, const cv::Point2d& p);

// Local scale of H_WI at pixel p_I: the square root of the plane area (m^2) spanned by the pixel steps +u and +v
// from p_I (forward differences), metres per px. InvalidArgument if p_I or a neighbour maps to infinity.
absl::StatusOr<double> LocalMetresPerPixel(const cv::Matx33d& H_WI, const cv::Point2d& p_I);

// A 2D pose in the image: a point and a direction.
struct ImagePose2d {
  cv::Point2d p_I;          // px, (u right, v down)
  double angle_rad = 0.0;   // direction from image +u towards +v (clockwise on screen, as OpenCV's minAreaRect
                            // and the seed's "clockwise is positive"), radians
};

// A 2D pose in the robot work plane (X_WO restricted to the plane).
struct PlanePose2d {
  double x_m = 0.0;      // metres, robot plane
  double y_m = 0.0;      // metres, robot plane
  double yaw_rad = 0.0;  // angle of the part's direction from robot +X towards +Y, radians in (-pi, pi]
};

// Maps an image pose to the robot plane: the centre is mapped through H_WI and so is a point `probe_px` pixels
// along the image direction; the yaw is that of their difference in the robot plane (exact for a homography,
// which maps straight lines to straight lines).
absl::StatusOr<PlanePose2d> MapImagePoseToPlane(const cv::Matx33d& H_WI, const ImagePose2d& pose_I,
                                                double probe_px = 10.0);

// Inverse of MapImagePoseToPlane: maps a robot-plane pose into the image through H_WI^-1, probing
// `probe_m` metres along the yaw direction.
absl::StatusOr<ImagePose2d> MapPlanePoseToImage(const cv::Matx33d& H_WI, const PlanePose2d& pose_W,
                                                double probe_m = 0.01);

// Wraps an angle to (-pi, pi] (radians).
double WrapAngle(double angle_rad);

}  // namespace binpick
