#include "clients/cell/proto_convert.h"

#include <utility>

namespace binpick::cell {

namespace v1 = binpick::v1;

Eigen::Isometry3d IsometryFromProto(const v1::Pose& X_AB) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (X_AB.position_m_size() == 3) {
    X.translation() = Eigen::Vector3d(X_AB.position_m(0), X_AB.position_m(1), X_AB.position_m(2));
  }
  if (X_AB.quaternion_wxyz_size() == 4) {
    X.linear() = Eigen::Quaterniond(X_AB.quaternion_wxyz(0), X_AB.quaternion_wxyz(1), X_AB.quaternion_wxyz(2),
                                    X_AB.quaternion_wxyz(3))
                     .normalized()
                     .toRotationMatrix();
  }
  return X;
}

v1::PlanPicksRequest PlanPicksRequestFor(const CellLoopOptions& options, SensorFrame&& frame) {
  v1::PlanPicksRequest request;
  request.set_cell(options.cell);
  request.set_part(options.part);
  request.set_gripper(options.gripper);
  if (frame.depth) {
    v1::DepthImage* depth = request.mutable_depth_image();
    depth->set_data(std::move(frame.data));
    depth->set_fx_px(frame.fx_px);
    depth->set_fy_px(frame.fy_px);
    depth->set_cx_px(frame.cx_px);
    depth->set_cy_px(frame.cy_px);
    depth->set_depth_scale_m(frame.depth_scale_m);
  } else {
    v1::Image* image = request.mutable_image();
    image->set_data(std::move(frame.data));
    if (frame.raw_gray8) {
      image->set_encoding(v1::IMAGE_ENCODING_GRAY8);
      image->set_width_px(frame.width_px);
      image->set_height_px(frame.height_px);
    }
  }
  return request;
}

v1::ReportPickOutcomeRequest PickOutcomeReport(const CellLoopOptions& options, const v1::PlanPicksResponse& reply,
                                               const v1::Grasp& grasp, bool held) {
  v1::ReportPickOutcomeRequest report;
  report.set_cell(options.cell);
  report.set_part(reply.part().empty() ? options.part : reply.part());
  report.set_grasp_point(grasp.grasp_point());
  *report.mutable_x_wt() = grasp.x_wt();
  report.set_success(held);
  if (!held) report.set_reason("empty gripper after closing");
  return report;
}

}  // namespace binpick::cell
