#include "engine/recognition2d/blob_plateau.h"

#include <array>

#include <opencv2/imgproc.hpp>

namespace binpick {

double BlobPlateauFraction(const cv::Mat& gray, const std::vector<cv::Point>& contour, const cv::Point& offset,
                           bool part_brighter, int* p75_level) {
  const cv::Rect box = (cv::boundingRect(contour) + offset) & cv::Rect(0, 0, gray.cols, gray.rows);
  if (box.area() <= 0) return 0.0;
  cv::Mat inside = cv::Mat::zeros(box.size(), CV_8UC1);
  cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{contour}, cv::Scalar(255), cv::LINE_8, 0, offset - box.tl());
  std::array<int, 256> hist{};
  int n = 0;
  for (int v = 0; v < box.height; ++v) {
    const uchar* m = inside.ptr<uchar>(v);
    const uchar* g = gray.ptr<uchar>(box.y + v) + box.x;
    for (int u = 0; u < box.width; ++u) {
      if (!m[u]) continue;
      ++hist[part_brighter ? g[u] : 255 - g[u]];
      ++n;
    }
  }
  if (n == 0) return 0.0;
  int acc = 0, p5 = 0, p75 = 255;
  bool have_p5 = false;
  for (int i = 0; i < 256; ++i) {
    acc += hist[i];
    if (!have_p5 && acc >= 0.05 * n) { p5 = i; have_p5 = true; }
    if (acc >= 0.75 * n) { p75 = i; break; }
  }
  if (p75_level != nullptr) *p75_level = p75;
  const double mid = 0.5 * (p5 + p75);
  int above = 0;
  for (int i = 0; i < 256; ++i) above += i > mid ? hist[i] : 0;
  return static_cast<double>(above) / n;
}

}  // namespace binpick
