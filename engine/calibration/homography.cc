#include "engine/calibration/homography.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

bool Finite(const cv::Point2d& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// Twice the triangle area over the longest side squared: 0 for collinear points, ~1 for a well-shaped triangle.
double TriangleShape(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  const double area2 = std::abs((b - a).cross(c - a));
  const double longest2 = std::max({(b - a).dot(b - a), (c - b).dot(c - b), (a - c).dot(a - c)});
  return longest2 > 0.0 ? area2 / longest2 : 0.0;
}

cv::Matx33d Normalised(const cv::Mat& H) {
  cv::Matx33d M;
  H.convertTo(cv::Mat(3, 3, CV_64F, M.val), CV_64F);
  if (std::abs(M(2, 2)) > 1e-300) M *= 1.0 / M(2, 2);
  return M;
}

absl::StatusOr<HomographyFit> FitWithResiduals(const cv::Matx33d& H_WI, const std::vector<PlanePointPair>& pairs,
                                               std::vector<bool> inliers, std::string method) {
  HomographyFit fit;
  fit.H_WI = H_WI;
  fit.method = std::move(method);
  fit.inliers = std::move(inliers);
  double sum2 = 0.0;
  int n = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    absl::StatusOr<cv::Point2d> p_W = ApplyHomography(H_WI, pairs[i].p_I);
    if (!p_W.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("homography is degenerate: pixel pair ", i,
                                                     " maps to infinity; check the point pairs"));
    }
    const double r = cv::norm(*p_W - pairs[i].p_W);
    fit.residuals_m.push_back(r);
    if (fit.inliers[i]) {
      sum2 += r * r;
      ++n;
    }
  }
  fit.rms_m = n > 0 ? std::sqrt(sum2 / n) : 0.0;
  return fit;
}

// The four extreme inner corners of a checkerboard grid (columns, rows): (0, 0), (cols-1, 0), (0, rows-1), last.
std::array<cv::Point2i, 4> GridExtremes(cv::Size inner_corners) {
  const int cols = inner_corners.width, rows = inner_corners.height;
  return {cv::Point2i(0, 0), cv::Point2i(cols - 1, 0), cv::Point2i(0, rows - 1), cv::Point2i(cols - 1, rows - 1)};
}

// The grid extremes sorted into image upper-left/upper-right/bottom-left/bottom-right: order[k] is the index into
// GridExtremes of image corner k (UL, UR, BL, BR). InvalidArgument when a board turned by about 45 degrees makes
// them ambiguous.
absl::StatusOr<std::array<int, 4>> OuterCornerOrder(const std::vector<cv::Point2f>& corners, cv::Size inner_corners) {
  const std::array<cv::Point2i, 4> grid_extremes = GridExtremes(inner_corners);
  std::array<int, 4> order{};
  std::array<double, 4> s, d;
  for (int k = 0; k < 4; ++k) {
    const cv::Point2d p(corners[grid_extremes[k].y * inner_corners.width + grid_extremes[k].x]);
    s[k] = p.x + p.y;
    d[k] = p.x - p.y;
  }
  order[0] = static_cast<int>(std::min_element(s.begin(), s.end()) - s.begin());
  order[3] = static_cast<int>(std::max_element(s.begin(), s.end()) - s.begin());
  order[1] = static_cast<int>(std::max_element(d.begin(), d.end()) - d.begin());
  order[2] = static_cast<int>(std::min_element(d.begin(), d.end()) - d.begin());
  std::array<int, 4> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  if (std::unique(sorted.begin(), sorted.end()) != sorted.end()) {
    return absl::InvalidArgumentError(
        "checkerboard is rotated about 45 degrees in the image: its outer corners cannot be told apart as "
        "upper-left/upper-right/bottom-left/bottom-right; turn the board");
  }
  return order;
}

// UL-UR and UL-BL of the taught corners must span the grid's width or height (which one depends on the board's
// rotation, seen from the grid extremes at UL and UR), within 5 %.
absl::Status CheckTaughtSpans(const std::array<cv::Point2d, 4>& p_W_outer, const cv::Point2i& g_ul,
                              const cv::Point2i& g_ur, cv::Size inner_corners, double square_size_m) {
  const int cols = inner_corners.width, rows = inner_corners.height;
  const double a = cv::norm(p_W_outer[1] - p_W_outer[0]);
  const double b = cv::norm(p_W_outer[2] - p_W_outer[0]);
  const bool ur_along_cols = g_ul.y == g_ur.y;
  const double expect_a = (ur_along_cols ? cols - 1 : rows - 1) * square_size_m;
  const double expect_b = (ur_along_cols ? rows - 1 : cols - 1) * square_size_m;
  if (std::abs(a - expect_a) > 0.05 * expect_a || std::abs(b - expect_b) > 0.05 * expect_b) {
    return absl::InvalidArgumentError(absl::StrCat(
        "taught corners do not match the board: upper-left to upper-right is ", a * 1e3, " mm (board: ",
        expect_a * 1e3, " mm), upper-left to bottom-left is ", b * 1e3, " mm (board: ", expect_b * 1e3, " mm)"));
  }
  return absl::OkStatus();
}

}  // namespace

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // in [-pi, pi]
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

absl::Status ValidatePlanePointPairs(const std::vector<PlanePointPair>& pairs, const HomographyParams& params) {
  if (pairs.size() < 4) {
    return absl::InvalidArgumentError(absl::StrCat("a homography needs at least 4 point pairs, got ",
                                                   pairs.size(), "; add pairs"));
  }
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (!Finite(pairs[i].p_I) || !Finite(pairs[i].p_W)) {
      return absl::InvalidArgumentError(absl::StrCat("point pair ", i, " has a NaN or infinite coordinate"));
    }
  }
  for (size_t i = 0; i < pairs.size(); ++i) {
    for (size_t j = i + 1; j < pairs.size(); ++j) {
      if (cv::norm(pairs[i].p_I - pairs[j].p_I) < 1e-6) {
        return absl::InvalidArgumentError(
            absl::StrCat("point pairs ", i, " and ", j, " have the same pixel (", pairs[i].p_I.x, ", ",
                         pairs[i].p_I.y, "); each pair must be a distinct point"));
      }
      if (cv::norm(pairs[i].p_W - pairs[j].p_W) < 1e-9) {
        return absl::InvalidArgumentError(
            absl::StrCat("point pairs ", i, " and ", j, " have the same robot point (", pairs[i].p_W.x, ", ",
                         pairs[i].p_W.y, ") m; each pair must be a distinct point"));
      }
    }
  }
  const auto check_plane = [&](bool image) -> absl::Status {
    const auto pt = [&](size_t k) { return image ? pairs[k].p_I : pairs[k].p_W; };
    const char* plane = image ? "image" : "robot";
    double best = 0.0;
    for (size_t i = 0; i < pairs.size(); ++i) {
      for (size_t j = i + 1; j < pairs.size(); ++j) {
        for (size_t k = j + 1; k < pairs.size(); ++k) {
          const double shape = TriangleShape(pt(i), pt(j), pt(k));
          best = std::max(best, shape);
          if (pairs.size() == 4 && shape < params.collinear_tolerance) {
            return absl::InvalidArgumentError(absl::StrCat("point pairs ", i, ", ", j, ", ", k, " are collinear in ",
                                                           "the ", plane, " plane; with 4 pairs no 3 may lie on ",
                                                           "one line: spread the points out"));
          }
        }
      }
    }
    if (best < params.collinear_tolerance) {
      return absl::InvalidArgumentError(
          absl::StrCat("all point pairs are collinear in the ", plane, " plane; spread the points out"));
    }
    return absl::OkStatus();
  };
  if (absl::Status s = check_plane(true); !s.ok()) return s;
  return check_plane(false);
}

absl::StatusOr<HomographyFit> SolveHomography(const std::vector<PlanePointPair>& pairs,
                                              const HomographyParams& params) {
  if (absl::Status s = ValidatePlanePointPairs(pairs, params); !s.ok()) return s;
  if (!(params.ransac_threshold_m > 0.0)) {
    return absl::InvalidArgumentError("ransac_threshold_m must be > 0");
  }
  std::vector<cv::Point2f> src, dst;
  std::vector<cv::Point2d> srcd, dstd;
  for (const PlanePointPair& p : pairs) {
    src.emplace_back(static_cast<float>(p.p_I.x), static_cast<float>(p.p_I.y));
    dst.emplace_back(static_cast<float>(p.p_W.x), static_cast<float>(p.p_W.y));
    srcd.push_back(p.p_I);
    dstd.push_back(p.p_W);
  }
  if (pairs.size() == 4) {
    const cv::Mat H = cv::getPerspectiveTransform(src, dst);
    return FitWithResiduals(Normalised(H), pairs, std::vector<bool>(4, true), "getPerspectiveTransform");
  }
  cv::Mat mask;
  const cv::Mat H = cv::findHomography(srcd, dstd, cv::RANSAC, params.ransac_threshold_m, mask, 2000, 0.999);
  if (H.empty()) {
    return absl::InvalidArgumentError(
        "findHomography found no consistent homography (too few inliers within the RANSAC threshold); "
        "check the point pairs or raise ransac_threshold_m");
  }
  std::vector<bool> inliers(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) inliers[i] = mask.at<uchar>(static_cast<int>(i)) != 0;
  return FitWithResiduals(Normalised(H), pairs, std::move(inliers), "findHomography-RANSAC");
}

absl::StatusOr<HomographyFit> SolveHomographyFromCheckerboard(const cv::Mat& gray, cv::Size inner_corners,
                                                              const std::array<cv::Point2d, 4>& p_W_outer,
                                                              double square_size_m) {
  if (gray.empty() || gray.cols <= 0 || gray.rows <= 0) {
    return absl::InvalidArgumentError("checkerboard image is empty");
  }
  if (gray.type() != CV_8UC1) {
    return absl::InvalidArgumentError("checkerboard image must be 8-bit single channel (gray8)");
  }
  if (inner_corners.width < 2 || inner_corners.height < 2) {
    return absl::InvalidArgumentError("checkerboard inner-corner grid must be at least 2 x 2");
  }
  for (const cv::Point2d& p : p_W_outer) {
    if (!Finite(p)) return absl::InvalidArgumentError("taught checkerboard corner has a NaN coordinate");
  }
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(gray, inner_corners, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return absl::InvalidArgumentError(absl::StrCat("no ", inner_corners.width, " x ", inner_corners.height,
                                                   " inner-corner checkerboard found in the image"));
  }
  cv::cornerSubPix(gray, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 40, 0.01));
  const int cols = inner_corners.width, rows = inner_corners.height;
  const std::array<cv::Point2i, 4> grid_extremes = GridExtremes(inner_corners);
  const auto image_of = [&](const cv::Point2i& g) { return cv::Point2d(corners[g.y * cols + g.x]); };
  absl::StatusOr<std::array<int, 4>> sorted_order = OuterCornerOrder(corners, inner_corners);
  if (!sorted_order.ok()) return sorted_order.status();
  const std::array<int, 4>& order = *sorted_order;
  if (square_size_m > 0.0) {
    if (absl::Status s = CheckTaughtSpans(p_W_outer, grid_extremes[order[0]], grid_extremes[order[1]],
                                          inner_corners, square_size_m);
        !s.ok()) {
      return s;
    }
  }
  // Board grid coordinates (i, j) -> robot plane, through the 4 taught corners (a plane-to-plane map).
  std::vector<cv::Point2f> grid4, robot4;
  for (int k = 0; k < 4; ++k) {
    const cv::Point2i g = grid_extremes[order[k]];
    grid4.emplace_back(static_cast<float>(g.x), static_cast<float>(g.y));
    robot4.emplace_back(static_cast<float>(p_W_outer[k].x), static_cast<float>(p_W_outer[k].y));
  }
  std::vector<PlanePointPair> taught(4);
  for (int k = 0; k < 4; ++k) taught[k] = {image_of(grid_extremes[order[k]]), p_W_outer[k]};
  if (absl::Status s = ValidatePlanePointPairs(taught); !s.ok()) return s;
  const cv::Matx33d H_WG = Normalised(cv::getPerspectiveTransform(grid4, robot4));
  std::vector<PlanePointPair> pairs;
  std::vector<cv::Point2d> src, dst;
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      absl::StatusOr<cv::Point2d> p_W = ApplyHomography(H_WG, cv::Point2d(i, j));
      if (!p_W.ok()) return absl::InvalidArgumentError("taught checkerboard corners are degenerate");
      pairs.push_back({cv::Point2d(corners[j * cols + i]), *p_W});
      src.push_back(pairs.back().p_I);
      dst.push_back(*p_W);
    }
  }
  const cv::Mat H = cv::findHomography(src, dst, 0);
  if (H.empty()) return absl::InvalidArgumentError("checkerboard homography fit failed (degenerate corners)");
  return FitWithResiduals(Normalised(H), pairs, std::vector<bool>(pairs.size(), true), "checkerboard");
}

absl::StatusOr<cv::Point2d> ApplyHomography(const cv::Matx33d& H, const cv::Point2d& p) {
  if (!Finite(p)) return absl::InvalidArgumentError("point has a NaN or infinite coordinate");
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  const double scale = std::abs(q[0]) + std::abs(q[1]) + 1e-300;
  if (!(std::abs(q[2]) > 1e-12 * scale) || !std::isfinite(q[2])) {
    return absl::InvalidArgumentError("point maps to infinity through the homography (on its horizon line)");
  }
  return cv::Point2d(q[0] / q[2], q[1] / q[2]);
}

absl::StatusOr<double> LocalMetresPerPixel(const cv::Matx33d& H_WI, const cv::Point2d& p_I) {
  absl::StatusOr<cv::Point2d> a = ApplyHomography(H_WI, p_I);
  if (!a.ok()) return a.status();
  absl::StatusOr<cv::Point2d> b = ApplyHomography(H_WI, p_I + cv::Point2d(1, 0));
  if (!b.ok()) return b.status();
  absl::StatusOr<cv::Point2d> c = ApplyHomography(H_WI, p_I + cv::Point2d(0, 1));
  if (!c.ok()) return c.status();
  return std::sqrt(std::abs((*b - *a).cross(*c - *a)));
}

absl::StatusOr<PlanePose2d> MapImagePoseToPlane(const cv::Matx33d& H_WI, const ImagePose2d& pose_I,
                                                double probe_px) {
  if (!std::isfinite(pose_I.angle_rad) || !(probe_px > 0.0)) {
    return absl::InvalidArgumentError("image pose angle must be finite and probe_px > 0");
  }
  const cv::Point2d q_I = pose_I.p_I + probe_px * cv::Point2d(std::cos(pose_I.angle_rad), std::sin(pose_I.angle_rad));
  absl::StatusOr<cv::Point2d> p_W = ApplyHomography(H_WI, pose_I.p_I);
  if (!p_W.ok()) return p_W.status();
  absl::StatusOr<cv::Point2d> q_W = ApplyHomography(H_WI, q_I);
  if (!q_W.ok()) return q_W.status();
  const cv::Point2d d_W = *q_W - *p_W;
  return PlanePose2d{p_W->x, p_W->y, WrapAngle(std::atan2(d_W.y, d_W.x))};
}

absl::StatusOr<ImagePose2d> MapPlanePoseToImage(const cv::Matx33d& H_WI, const PlanePose2d& pose_W,
                                                double probe_m) {
  if (!std::isfinite(pose_W.yaw_rad) || !(probe_m > 0.0)) {
    return absl::InvalidArgumentError("plane pose yaw must be finite and probe_m > 0");
  }
  if (std::abs(cv::determinant(H_WI)) < 1e-300) return absl::InvalidArgumentError("homography is singular");
  const cv::Matx33d H_IW = H_WI.inv();
  const cv::Point2d p_W(pose_W.x_m, pose_W.y_m);
  const cv::Point2d q_W = p_W + probe_m * cv::Point2d(std::cos(pose_W.yaw_rad), std::sin(pose_W.yaw_rad));
  absl::StatusOr<cv::Point2d> p_I = ApplyHomography(H_IW, p_W);
  if (!p_I.ok()) return p_I.status();
  absl::StatusOr<cv::Point2d> q_I = ApplyHomography(H_IW, q_W);
  if (!q_I.ok()) return q_I.status();
  const cv::Point2d d_I = *q_I - *p_I;
  return ImagePose2d{*p_I, WrapAngle(std::atan2(d_I.y, d_I.x))};
}

}  // namespace binpick
