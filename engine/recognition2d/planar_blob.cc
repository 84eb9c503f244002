#include "engine/recognition2d/planar_blob.h"

#include <utility>

#include <opencv2/imgproc.hpp>

namespace binpick {

BlobContours FindBlobContours(const cv::Mat& binary) {
  BlobContours out;
  cv::findContours(binary, out.contours, out.hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  return out;
}

void RegionMoments(const std::vector<std::vector<cv::Point2f>>& rings, double* area, cv::Point2d* centroid) {
  double m00 = 0, m10 = 0, m01 = 0;
  for (size_t r = 0; r < rings.size(); ++r) {
    const cv::Moments m = cv::moments(rings[r]);
    const double sign = r == 0 ? 1.0 : -1.0;
    m00 += sign * m.m00;
    m10 += sign * m.m10;
    m01 += sign * m.m01;
  }
  *area = m00;
  *centroid = m00 > 0 ? cv::Point2d(m10 / m00, m01 / m00) : cv::Point2d(0, 0);
}

PlanarBlob BlobInPlane(const BlobContours& contours, int outer, const cv::Point2d& roi_offset_I,
                       const cv::Matx33d& H_WI, double min_hole_area_px) {
  PlanarBlob blob;
  const auto add_ring = [&](const std::vector<cv::Point>& ring_px) {
    std::vector<cv::Point2d> src(ring_px.size()), dst;
    for (size_t k = 0; k < ring_px.size(); ++k) src[k] = cv::Point2d(ring_px[k]) + roi_offset_I;
    cv::perspectiveTransform(src, dst, cv::Matx33d(H_WI));
    blob.rings_Wf.emplace_back(dst.begin(), dst.end());
    blob.rings_W.push_back(std::move(dst));
  };
  add_ring(contours.contours[outer]);
  for (int ch = contours.hierarchy[outer][2]; ch >= 0; ch = contours.hierarchy[ch][0]) {
    if (cv::contourArea(contours.contours[ch]) > min_hole_area_px) add_ring(contours.contours[ch]);
  }
  RegionMoments(blob.rings_Wf, &blob.area_m2, &blob.centroid_W);
  return blob;
}

}  // namespace binpick
