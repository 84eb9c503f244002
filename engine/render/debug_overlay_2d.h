#pragma once
// Debug picture of a 2D pick: the camera image with the found parts (outline, the seed's minimum-area rectangle,
// origin and +X axis with the angle), the ranked grasps (rank, closing direction) and the rejected blobs
// (faint, with their reason). Labels never overlap (engine/render/label_layout.h: placed around what they name,
// with a leader line when moved away; grasps first, then parts, then rejected blobs). Free function; thread-safe.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/calibration/homography.h"
#include "engine/render/label_layout.h"

namespace binpick {

struct DebugOverlay2d {
  struct Part {
    int id = 0;
    std::vector<cv::Point> contour_I;  // px
    cv::RotatedRect rect_I;            // px / deg (OpenCV)
    ImagePose2d pose_I;                // O and +X_O in the image
    double yaw_deg = 0.0;              // in the robot frame, printed beside it
    double score = 0.0;
  };
  struct Grasp {
    int rank = 0;
    ImagePose2d pose_I;  // TCP position and the direction of TCP +X (the fingers' closing direction)
    std::string label;   // grasp point name
  };
  struct Rejected {
    cv::Point2d centre_I;
    std::string reason;
  };
  std::vector<Part> parts;
  std::vector<Grasp> grasps;  // rank order
  std::vector<Rejected> rejected;
  std::string caption;        // first line, top left
};

// The annotated image as PNG bytes. InvalidArgument for an empty or non-8-bit image. `layout` (may be null)
// receives where the labels went.
absl::StatusOr<std::string> RenderDebugOverlay2dPng(const cv::Mat& image, const DebugOverlay2d& overlay,
                                                   DebugLabelLayout* layout = nullptr);

}  // namespace binpick
