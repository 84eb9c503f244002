#include "engine/recognition2d/blob_own_threshold.h"

#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace binpick {
namespace {

// Own levels closer than this to the image's leave the blob as it is.
constexpr double kMinLevelShift = 3.0;

// The median of `levels` over the non-zero pixels of `inside` (same size); -1 when there are none.
int MedianLevel(const cv::Mat& levels, const cv::Mat& inside) {
  std::array<int, 256> hist{};
  int n = 0;
  for (int v = 0; v < levels.rows; ++v) {
    const uchar* l = levels.ptr<uchar>(v);
    const uchar* m = inside.ptr<uchar>(v);
    for (int u = 0; u < levels.cols; ++u) {
      if (m[u]) {
        ++hist[l[u]];
        ++n;
      }
    }
  }
  int acc = 0;
  for (int i = 0; i < 256; ++i) {
    acc += hist[i];
    if (2 * acc >= n && n > 0) return i;
  }
  return -1;
}

// The connected pieces of `candidate` that meet a non-zero pixel of `seed`.
cv::Mat PiecesMeeting(const cv::Mat& candidate, const cv::Mat& seed) {
  cv::Mat labels;
  const int n = cv::connectedComponents(candidate, labels, 8, CV_32S);
  std::vector<uchar> keep(n, 0);
  for (int v = 0; v < labels.rows; ++v) {
    const int* l = labels.ptr<int>(v);
    const uchar* s = seed.ptr<uchar>(v);
    for (int u = 0; u < labels.cols; ++u) keep[l[u]] |= s[u] != 0;
  }
  keep[0] = 0;
  cv::Mat out(candidate.size(), CV_8UC1);
  for (int v = 0; v < labels.rows; ++v) {
    const int* l = labels.ptr<int>(v);
    uchar* o = out.ptr<uchar>(v);
    for (int u = 0; u < labels.cols; ++u) o[u] = keep[l[u]] ? 255 : 0;
  }
  return out;
}

}  // namespace

OwnLevelBlob SegmentBlobAtOwnLevel(const ForegroundMask& mask, const std::vector<cv::Point>& outer, int pad_px) {
  OwnLevelBlob out;
  if (!mask.noise_aware_threshold || mask.levels.empty() || outer.empty()) return out;
  const cv::Rect image(0, 0, mask.binary.cols, mask.binary.rows);
  cv::Rect box = cv::boundingRect(outer);
  box = cv::Rect(box.x - pad_px, box.y - pad_px, box.width + 2 * pad_px, box.height + 2 * pad_px) & image;
  // The blob alone (its outer contour filled, holes of the mask kept) and the other blobs in its crop.
  cv::Mat filled = cv::Mat::zeros(box.size(), CV_8UC1), own, others;
  cv::fillPoly(filled, std::vector<std::vector<cv::Point>>{outer}, cv::Scalar(255), cv::LINE_8, 0, -box.tl());
  cv::bitwise_and(filled, mask.binary(box), own);
  cv::bitwise_and(mask.binary(box), ~filled, others);
  const int part_level = MedianLevel(mask.levels(box), own);
  if (part_level < 0) return out;
  out.level = MidpointLevel(mask.belt_level, mask.belt_sigma, part_level);
  if (std::abs(out.level - mask.threshold_level) < kMinLevelShift) return out;
  cv::Mat candidate, grown_others;
  cv::threshold(mask.levels(box), candidate, out.level, 255, cv::THRESH_BINARY);
  cv::dilate(others, grown_others, cv::Mat());
  candidate.setTo(0, grown_others);
  out.binary = PiecesMeeting(candidate, own);
  out.offset = box.tl();
  out.changed = cv::countNonZero(out.binary != own) > 0;
  return out;
}

}  // namespace binpick
