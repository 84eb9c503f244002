#pragma once
// PartTemplate2d: a flat part's 2D template = its orthographic silhouette along the part's Z axis, as a binary
// mask on a regular grid of O's XY plane. Immutable value type after construction; safe to share read-only
// between threads.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

class PartTemplate2d {
 public:
  // Rasterises the triangles of `mesh_O` (metres, frame O) projected on O's XY plane at `m_per_px` metres per
  // mask pixel, with `margin_px` empty pixels around. InvalidArgument for an empty mesh, a mesh whose projection
  // has no area, a non-positive or non-finite resolution, or a mask that would exceed 4096 px a side.
  static absl::StatusOr<PartTemplate2d> FromMesh(const TriangleMesh& mesh_O, double m_per_px, int margin_px = 4);

  // From a reference mask (CV_8UC1, non-zero = part) at `m_per_px` metres per pixel, with the part origin O at
  // mask pixel `p_mask_O` (px; sub-pixel allowed). Mask column u runs along +X_O and row v along +Y_O.
  static absl::StatusOr<PartTemplate2d> FromMask(const cv::Mat& mask, double m_per_px, cv::Point2d p_mask_O);

  // Same from encoded PNG (or any format OpenCV decodes) bytes; the image is read as gray and binarised at 128.
  static absl::StatusOr<PartTemplate2d> FromMaskPng(const std::string& png_bytes, double m_per_px,
                                                    cv::Point2d p_mask_O);

  // Binary mask, CV_8UC1, 255 = part. Grid of O's XY plane: column u along +X_O, row v along +Y_O
  // (not a camera view). Pixel centres sit at integer (u, v).
  const cv::Mat& mask() const { return mask_; }
  // Grid resolution, metres per mask pixel.
  double m_per_px() const { return m_per_px_; }
  // Where the part origin O is in the mask, px.
  cv::Point2d p_mask_O() const { return p_mask_O_; }
  // Part silhouette area, square metres (pixel count times m_per_px^2).
  double area_m2() const { return area_m2_; }
  // Minimum-area rectangle of the silhouette, in O (centre and size in metres, angle in degrees as OpenCV).
  const cv::RotatedRect& min_area_rect_O() const { return rect_O_; }
  // Silhouette boundary points (outer and hole boundaries) in O, metres.
  const std::vector<cv::Point2d>& boundary_O() const { return boundary_O_; }

  // Mask pixel <-> O coordinates (metres).
  cv::Point2d MaskToO(const cv::Point2d& p_mask) const { return (p_mask - p_mask_O_) * m_per_px_; }
  cv::Point2d OToMask(const cv::Point2d& p_O) const { return p_O * (1.0 / m_per_px_) + p_mask_O_; }

 private:
  static absl::StatusOr<PartTemplate2d> FromBinary(const cv::Mat& mask, double m_per_px, cv::Point2d p_mask_O);

  cv::Mat mask_;
  double m_per_px_ = 0.0;
  cv::Point2d p_mask_O_;
  double area_m2_ = 0.0;
  cv::RotatedRect rect_O_;
  std::vector<cv::Point2d> boundary_O_;
};

}  // namespace binpick
