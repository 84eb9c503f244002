#include "engine/render/label_layout.h"

#include <algorithm>
#include <optional>
#include <utility>

#include <opencv2/imgproc.hpp>

namespace binpick {
namespace {

const cv::Scalar kShadow(0, 0, 0);

// Places label boxes greedily (see the header); free = inside the picture, clear of the reserved bands, of the
// boxes placed before (a pixel apart at least) and of every anchor.
class LabelPlacer {
 public:
  LabelPlacer(cv::Size picture, std::vector<cv::Rect> reserved, std::vector<cv::Point> anchors)
      : picture_(picture), reserved_(std::move(reserved)), anchors_(std::move(anchors)) {}

  // The box for a label of `size` near `anchor`, and whether it is away from it (then it gets a leader line).
  std::optional<std::pair<cv::Rect, bool>> Place(cv::Point anchor, cv::Size size) {
    static constexpr int kRadii[] = {6, 16, 30, 48, 70, 100, 140};
    static constexpr int kDirs[8][2] = {{1, -1}, {1, 1}, {-1, -1}, {-1, 1}, {1, 0}, {-1, 0}, {0, -1}, {0, 1}};
    for (int radius : kRadii) {
      for (const auto& d : kDirs) {
        // The box lies on the side of the direction, its near corner or edge `radius` from the anchor.
        const int x = d[0] > 0   ? anchor.x + radius
                      : d[0] < 0 ? anchor.x - radius - size.width
                                 : anchor.x - size.width / 2;
        const int y = d[1] > 0   ? anchor.y + radius
                      : d[1] < 0 ? anchor.y - radius - size.height
                                 : anchor.y - size.height / 2;
        const cv::Rect box(x, y, size.width, size.height);
        if (!Free(box)) continue;
        placed_.push_back(box);
        return std::make_pair(box, radius > kRadii[0]);
      }
    }
    return std::nullopt;
  }
  const std::vector<cv::Rect>& placed() const { return placed_; }

 private:
  bool Free(const cv::Rect& box) const {
    if ((box & cv::Rect(0, 0, picture_.width, picture_.height)) != box) return false;
    for (const cv::Rect& r : reserved_) {
      if ((box & r).area() > 0) return false;
    }
    for (const cv::Rect& r : placed_) {
      if ((box & cv::Rect(r.x - 1, r.y - 1, r.width + 2, r.height + 2)).area() > 0) return false;
    }
    for (const cv::Point& a : anchors_) {
      if (box.contains(a)) return false;
    }
    return true;
  }

  cv::Size picture_;
  std::vector<cv::Rect> reserved_;
  std::vector<cv::Point> anchors_;
  std::vector<cv::Rect> placed_;
};

}  // namespace

DebugLabelLayout DrawLabels(const std::vector<LabelRequest>& labels, const std::vector<cv::Rect>& reserved,
                            cv::Mat& canvas) {
  DebugLabelLayout layout;
  layout.reserved = reserved;
  std::vector<cv::Point> anchors;
  for (const LabelRequest& l : labels) anchors.push_back(l.anchor);
  LabelPlacer placer(canvas.size(), reserved, anchors);
  for (const LabelRequest& l : labels) {
    int baseline = 0;
    const cv::Size text = cv::getTextSize(l.text, cv::FONT_HERSHEY_SIMPLEX, l.scale, l.thickness + 2, &baseline);
    const std::optional<std::pair<cv::Rect, bool>> spot = placer.Place(l.anchor, text + cv::Size(4, baseline + 4));
    if (!spot) {
      ++layout.labels_dropped;
      continue;
    }
    const cv::Rect& box = spot->first;
    if (spot->second) {
      const cv::Point end(std::clamp(l.anchor.x, box.x, box.x + box.width - 1),
                          std::clamp(l.anchor.y, box.y, box.y + box.height - 1));
      cv::line(canvas, l.anchor, end, kShadow, 3, cv::LINE_AA);
      cv::line(canvas, l.anchor, end, l.colour, 1, cv::LINE_AA);
    }
    cv::Mat shade = canvas(box & cv::Rect(0, 0, canvas.cols, canvas.rows));  // Free() keeps it inside; clipped anyway
    shade.convertTo(shade, -1, 0.3);
    const cv::Point at(box.x + 2, box.y + 2 + text.height);
    cv::putText(canvas, l.text, at, cv::FONT_HERSHEY_SIMPLEX, l.scale, kShadow, l.thickness + 2, cv::LINE_AA);
    cv::putText(canvas, l.text, at, cv::FONT_HERSHEY_SIMPLEX, l.scale, l.colour, l.thickness, cv::LINE_AA);
  }
  layout.label_boxes = placer.placed();
  return layout;
}

}  // namespace binpick
