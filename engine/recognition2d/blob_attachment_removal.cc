#include "engine/recognition2d/blob_attachment_removal.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace binpick {

int AttachmentReachPx(int radius_px) {
  return std::max(1, static_cast<int>(std::ceil((std::sqrt(2.0) - 1.0) * radius_px + 0.5)));
}

CleanedBlob RemoveBlobAttachments(const cv::Mat& binary, const std::vector<cv::Point>& outer, int radius_px,
                                  int reach_px) {
  CleanedBlob out;
  if (radius_px < 1 || outer.empty()) return out;
  const int pad = radius_px + reach_px + 1;
  const cv::Rect image(0, 0, binary.cols, binary.rows);
  cv::Rect box = cv::boundingRect(outer);
  box = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) & image;
  out.offset = box.tl();
  // The blob alone: its outer contour filled, and of the mask inside it (its holes stay holes).
  cv::Mat blob = cv::Mat::zeros(box.size(), CV_8UC1);
  cv::fillPoly(blob, std::vector<std::vector<cv::Point>>{outer}, cv::Scalar(255), cv::LINE_8, 0, -box.tl());
  cv::bitwise_and(blob, binary(box), blob);
  cv::Mat opened, reach, cleaned;
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * radius_px + 1, 2 * radius_px + 1});
  cv::morphologyEx(blob, opened, cv::MORPH_OPEN, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::dilate(opened, reach, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * reach_px + 1, 2 * reach_px + 1}),
             cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::bitwise_and(blob, reach, cleaned);
  out.removed_px = cv::countNonZero(blob) - cv::countNonZero(cleaned);
  if (out.removed_px == 0) return out;
  out.changed = true;
  out.contours = FindBlobContours(cleaned);
  return out;
}

}  // namespace binpick
