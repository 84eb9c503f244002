#include "engine/render/debug_overlay_2d.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

// Three L joints close together on a belt, two grasps on each and two rejected blobs near them: the crowded case
// where part labels, grasp names and reasons used to be drawn on top of each other.
DebugOverlay2d CrowdedBelt() {
  DebugOverlay2d overlay;
  overlay.caption = "parts/l-joint  3 found, 6 grasps, image PARTS_FOUND";
  for (int i = 0; i < 3; ++i) {
    DebugOverlay2d::Part part;
    part.id = i;
    const cv::Point2f centre(200.0f + 45.0f * i, 240.0f + 10.0f * i);
    part.rect_I = cv::RotatedRect(centre, cv::Size2f(60, 40), 20.0f * i);
    part.pose_I.p_I = cv::Point2d(centre.x, centre.y);
    part.yaw_deg = -143.9 + 60 * i;
    part.score = 0.96;
    overlay.parts.push_back(part);
    for (int k = 0; k < 2; ++k) {
      DebugOverlay2d::Grasp grasp;
      grasp.rank = 2 * i + k + 1;
      grasp.pose_I.p_I = cv::Point2d(centre.x - 15 + 30 * k, centre.y + 8);
      grasp.label = k == 0 ? "arm_x_end" : "arm_y_end";
      overlay.grasps.push_back(grasp);
    }
  }
  overlay.rejected.push_back({cv::Point2d(230, 262), "TOUCHES_BORDER"});
  overlay.rejected.push_back({cv::Point2d(260, 250), "TOUCHES_BORDER"});
  return overlay;
}

TEST(DebugOverlay2dLayout, LabelsOfACrowdedBeltNeverOverlapNorCoverTheCaption) {
  const cv::Mat image(480, 640, CV_8UC1, cv::Scalar(40));
  DebugLabelLayout layout;
  absl::StatusOr<std::string> png = RenderDebugOverlay2dPng(image, CrowdedBelt(), &layout);
  ASSERT_TRUE(png.ok()) << png.status();
  EXPECT_EQ(layout.label_boxes.size(), 3u + 6u + 2u);
  EXPECT_EQ(layout.labels_dropped, 0);
  ASSERT_EQ(layout.reserved.size(), 1u);
  for (size_t i = 0; i < layout.label_boxes.size(); ++i) {
    const cv::Rect& a = layout.label_boxes[i];
    EXPECT_EQ(a & cv::Rect(0, 0, 640, 480), a);
    EXPECT_EQ((a & layout.reserved[0]).area(), 0) << "label " << i << " on the caption";
    for (size_t j = i + 1; j < layout.label_boxes.size(); ++j) {
      EXPECT_EQ((a & layout.label_boxes[j]).area(), 0) << "labels " << i << " and " << j << " overlap";
    }
  }
}

}  // namespace
}  // namespace binpick
