#pragma once
// Label layout of the debug pictures: text labels placed where they overlap neither each other, nor the markers
// they name, nor reserved bands (caption, legend), with a leader line when a label had to move away from its
// anchor. Greedy, in the order given (put the important labels first): each label takes the first free spot on
// rings of growing radius around its anchor, in eight directions; a label with no free spot is dropped (the
// reply carries every name and reason in full). Free function; thread-safe.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace binpick {

// One label: its text, the picture point it names, and how it is drawn.
struct LabelRequest {
  std::string text;
  cv::Point anchor;
  cv::Scalar colour;
  double scale = 0.4;  // cv::FONT_HERSHEY_SIMPLEX scale
  int thickness = 1;
};

// Where the labels of one picture went (for tests of the layout).
struct DebugLabelLayout {
  std::vector<cv::Rect> label_boxes;  // every label drawn, text and its padding (they never intersect)
  std::vector<cv::Rect> reserved;     // bands no label covers (caption, legend)
  int labels_dropped = 0;             // labels with no free place left
};

// Places `labels` (in priority order) on `canvas` and draws them: a shaded box, the text, a leader line from the
// anchor when the box is not next to it. Returns the layout.
DebugLabelLayout DrawLabels(const std::vector<LabelRequest>& labels, const std::vector<cv::Rect>& reserved,
                            cv::Mat& canvas);

}  // namespace binpick
