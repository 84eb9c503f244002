#include "engine/render/debug_overlay_2d.h"

#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/status/status.h"
#include "engine/render/label_layout.h"

namespace binpick {
namespace {

const cv::Scalar kOutline(0, 220, 0);      // BGR
const cv::Scalar kRect(0, 200, 255);
const cv::Scalar kAxis(255, 80, 0);
const cv::Scalar kBest(0, 0, 255);
const cv::Scalar kOther(255, 0, 255);
const cv::Scalar kRejected(150, 150, 150);

cv::Point Px(const cv::Point2d& p) { return cv::Point(cvRound(p.x), cvRound(p.y)); }

void Text(cv::Mat& img, const std::string& text, cv::Point at, const cv::Scalar& colour, double scale = 0.45) {
  cv::putText(img, text, at + cv::Point(1, 1), cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

// Parts: outline, the seed's rectangle, origin and +X axis; their "#id yaw score" labels go to `labels`.
void DrawParts(const DebugOverlay2d& overlay, cv::Mat& canvas, std::vector<LabelRequest>* labels) {
  for (const auto& p : overlay.parts) {
    if (!p.contour_I.empty()) cv::polylines(canvas, p.contour_I, true, kOutline, 1, cv::LINE_AA);
    cv::Point2f corners[4];
    p.rect_I.points(corners);
    for (int i = 0; i < 4; ++i) cv::line(canvas, corners[i], corners[(i + 1) % 4], kRect, 1, cv::LINE_AA);
    const cv::Point2d axis(std::cos(p.pose_I.angle_rad), std::sin(p.pose_I.angle_rad));
    cv::arrowedLine(canvas, Px(p.pose_I.p_I), Px(p.pose_I.p_I + 30.0 * axis), kAxis, 2, cv::LINE_AA, 0, 0.25);
    cv::circle(canvas, Px(p.pose_I.p_I), 3, kAxis, cv::FILLED, cv::LINE_AA);
    char label[96];
    std::snprintf(label, sizeof(label), "#%d yaw %.1f deg  %.2f", p.id, p.yaw_deg, p.score);
    const cv::Rect bounds = p.rect_I.boundingRect();
    labels->push_back({label, cv::Point(bounds.x + bounds.width / 2, bounds.y), kOutline, 0.42, 1});
  }
}

// Grasps, best drawn last (on top): closing direction and TCP; their "rank name" labels (best first) go to `labels`.
void DrawGrasps(const DebugOverlay2d& overlay, cv::Mat& canvas, std::vector<LabelRequest>* labels) {
  for (auto it = overlay.grasps.rbegin(); it != overlay.grasps.rend(); ++it) {
    const cv::Scalar colour = it->rank == 1 ? kBest : kOther;
    const cv::Point2d across(std::cos(it->pose_I.angle_rad), std::sin(it->pose_I.angle_rad));
    cv::line(canvas, Px(it->pose_I.p_I - 12.0 * across), Px(it->pose_I.p_I + 12.0 * across), colour,
             it->rank == 1 ? 2 : 1, cv::LINE_AA);
    cv::circle(canvas, Px(it->pose_I.p_I), it->rank == 1 ? 5 : 3, colour, cv::FILLED, cv::LINE_AA);
  }
  for (const auto& g : overlay.grasps) {
    labels->push_back({std::to_string(g.rank) + " " + g.label, Px(g.pose_I.p_I), g.rank == 1 ? kBest : kOther,
                       g.rank == 1 ? 0.45 : 0.38, 1});
  }
}

}  // namespace

absl::StatusOr<std::string> RenderDebugOverlay2dPng(const cv::Mat& image, const DebugOverlay2d& overlay,
                                                   DebugLabelLayout* layout) {
  if (image.empty() || image.depth() != CV_8U) {
    return absl::InvalidArgumentError("debug overlay needs a non-empty 8-bit image");
  }
  cv::Mat canvas;
  if (image.channels() == 1) {
    cv::cvtColor(image, canvas, cv::COLOR_GRAY2BGR);
  } else {
    canvas = image.clone();
  }
  std::vector<LabelRequest> labels, part_labels;  // grasps first, then parts, then rejected blobs
  for (const auto& r : overlay.rejected) {
    cv::drawMarker(canvas, Px(r.centre_I), kRejected, cv::MARKER_TILTED_CROSS, 12, 1, cv::LINE_AA);
  }
  DrawParts(overlay, canvas, &part_labels);
  DrawGrasps(overlay, canvas, &labels);
  labels.insert(labels.end(), part_labels.begin(), part_labels.end());
  for (const auto& r : overlay.rejected) labels.push_back({r.reason, Px(r.centre_I), kRejected, 0.36, 1});
  std::vector<cv::Rect> reserved;
  if (!overlay.caption.empty()) {
    Text(canvas, overlay.caption, cv::Point(8, 18), cv::Scalar(255, 255, 255), 0.5);
    reserved.emplace_back(0, 0, canvas.cols, 26);
  }
  const DebugLabelLayout placed = DrawLabels(labels, reserved, canvas);
  if (layout != nullptr) *layout = placed;
  std::vector<uchar> png;
  if (!cv::imencode(".png", canvas, png)) return absl::InternalError("PNG encoding of the debug overlay failed");
  return std::string(png.begin(), png.end());
}

}  // namespace binpick
