#include "engine/recognition2d/part_template_2d.h"

#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"

namespace binpick {
namespace {
constexpr int kShift = 8;  // fixed-point fractional bits for sub-pixel polygon filling
constexpr int kMaxSide = 4096;
}  // namespace

absl::StatusOr<PartTemplate2d> PartTemplate2d::FromMesh(const TriangleMesh& mesh_O, double m_per_px,
                                                        int margin_px) {
  if (!(m_per_px > 0.0) || !std::isfinite(m_per_px)) {
    return absl::InvalidArgumentError("template resolution m_per_px must be a positive finite number");
  }
  if (mesh_O.vertices.empty() || mesh_O.triangles.empty()) {
    return absl::InvalidArgumentError("cannot build a 2D template from an empty mesh");
  }
  if (margin_px < 1) margin_px = 1;
  const Eigen::AlignedBox3d box = mesh_O.Bounds();
  if (!box.min().allFinite() || !box.max().allFinite()) {
    return absl::InvalidArgumentError("mesh has NaN or infinite vertices");
  }
  const double w_px = (box.max().x() - box.min().x()) / m_per_px;
  const double h_px = (box.max().y() - box.min().y()) / m_per_px;
  if (w_px + 2 * margin_px > kMaxSide || h_px + 2 * margin_px > kMaxSide) {
    return absl::InvalidArgumentError(absl::StrCat("template would be ", w_px, " x ", h_px,
                                                   " px; use a coarser m_per_px (max ", kMaxSide, " px a side)"));
  }
  const int cols = static_cast<int>(std::ceil(w_px)) + 2 * margin_px + 1;
  const int rows = static_cast<int>(std::ceil(h_px)) + 2 * margin_px + 1;
  // O's XY (metres) -> mask px: u = (x - x_min) / s + margin.
  const cv::Point2d p_mask_O(-box.min().x() / m_per_px + margin_px, -box.min().y() / m_per_px + margin_px);
  cv::Mat mask = cv::Mat::zeros(rows, cols, CV_8UC1);
  const double fixed = 1 << kShift;
  for (const auto& t : mesh_O.triangles) {
    cv::Point pts[3];
    for (int k = 0; k < 3; ++k) {
      const int32_t idx = t[k];
      if (idx < 0 || idx >= static_cast<int32_t>(mesh_O.vertices.size())) {
        return absl::InvalidArgumentError(absl::StrCat("mesh triangle index ", idx, " out of range"));
      }
      const Eigen::Vector3d& v = mesh_O.vertices[idx];
      pts[k] = cv::Point(static_cast<int>(std::lround((v.x() / m_per_px + p_mask_O.x) * fixed)),
                         static_cast<int>(std::lround((v.y() / m_per_px + p_mask_O.y) * fixed)));
    }
    cv::fillConvexPoly(mask, pts, 3, cv::Scalar(255), cv::LINE_8, kShift);
  }
  return FromBinary(mask, m_per_px, p_mask_O);
}

absl::StatusOr<PartTemplate2d> PartTemplate2d::FromMask(const cv::Mat& mask, double m_per_px,
                                                        cv::Point2d p_mask_O) {
  if (mask.empty()) return absl::InvalidArgumentError("template mask is empty");
  if (mask.type() != CV_8UC1) return absl::InvalidArgumentError("template mask must be 8-bit single channel");
  if (!(m_per_px > 0.0) || !std::isfinite(m_per_px)) {
    return absl::InvalidArgumentError("template resolution m_per_px must be a positive finite number");
  }
  if (!std::isfinite(p_mask_O.x) || !std::isfinite(p_mask_O.y)) {
    return absl::InvalidArgumentError("template origin p_mask_O must be finite");
  }
  // Pad by 2 px so the silhouette never touches the mask border (contours and distance fields need it).
  cv::Mat padded;
  cv::copyMakeBorder(mask != 0, padded, 2, 2, 2, 2, cv::BORDER_CONSTANT, cv::Scalar(0));
  return FromBinary(padded, m_per_px, p_mask_O + cv::Point2d(2, 2));
}

absl::StatusOr<PartTemplate2d> PartTemplate2d::FromMaskPng(const std::string& png_bytes, double m_per_px,
                                                           cv::Point2d p_mask_O) {
  if (png_bytes.empty()) return absl::InvalidArgumentError("template mask image bytes are empty");
  const cv::Mat buf(1, static_cast<int>(png_bytes.size()), CV_8UC1, const_cast<char*>(png_bytes.data()));
  const cv::Mat gray = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) return absl::InvalidArgumentError("template mask image bytes could not be decoded");
  return FromMask(gray >= 128, m_per_px, p_mask_O);
}

absl::StatusOr<PartTemplate2d> PartTemplate2d::FromBinary(const cv::Mat& mask, double m_per_px, cv::Point2d p_mask_O) {
  PartTemplate2d t;
  t.mask_ = mask;
  t.m_per_px_ = m_per_px;
  t.p_mask_O_ = p_mask_O;
  const int count = cv::countNonZero(mask);
  if (count < 16) {
    return absl::InvalidArgumentError(
        absl::StrCat("template silhouette has only ", count, " px; use a finer m_per_px or a larger mask"));
  }
  t.area_m2_ = count * m_per_px * m_per_px;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  std::vector<cv::Point2f> all_outer;
  for (const std::vector<cv::Point>& contour : contours) {
    for (const cv::Point& p : contour) {
      t.boundary_O_.push_back(t.MaskToO(cv::Point2d(p)));
      all_outer.emplace_back(static_cast<float>(t.boundary_O_.back().x), static_cast<float>(t.boundary_O_.back().y));
    }
  }
  t.rect_O_ = cv::minAreaRect(all_outer);
  return t;
}

}  // namespace binpick
