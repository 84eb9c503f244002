#include "clients/cell/proto_convert.h"

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"

namespace binpick::cell {

namespace v1 = binpick::v1;

namespace {
// As the API and README state for every pose.
constexpr double kUnitQuaternionTolerance = 1e-3;
}  // namespace

absl::StatusOr<Eigen::Isometry3d> IsometryFromProto(const v1::Pose& X_AB) {
  if (X_AB.position_m_size() != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("pose has ", X_AB.position_m_size(), " position numbers, needs 3 (x, y, z in metres)"));
  }
  if (X_AB.quaternion_wxyz_size() != 4) {
    return absl::InvalidArgumentError(
        absl::StrCat("pose has ", X_AB.quaternion_wxyz_size(), " quaternion numbers, needs 4 (w, x, y, z)"));
  }
  const Eigen::Vector3d p_AB(X_AB.position_m(0), X_AB.position_m(1), X_AB.position_m(2));
  const Eigen::Quaterniond q_AB(X_AB.quaternion_wxyz(0), X_AB.quaternion_wxyz(1), X_AB.quaternion_wxyz(2),
                                X_AB.quaternion_wxyz(3));
  if (!p_AB.allFinite() || !q_AB.coeffs().allFinite()) {
    return absl::InvalidArgumentError("pose has a non-finite number (NaN or infinity)");
  }
  if (std::abs(q_AB.norm() - 1.0) > kUnitQuaternionTolerance) {
    return absl::InvalidArgumentError(
        absl::StrCat("pose quaternion has norm ", q_AB.norm(), ", must be 1 within ", kUnitQuaternionTolerance));
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = p_AB;
  X.linear() = q_AB.normalized().toRotationMatrix();
  return X;
}

v1::PlanPicksRequest PlanPicksRequestFor(const CellLoopOptions& options, SensorFrame&& frame) {
  v1::PlanPicksRequest request;
  request.set_cell(options.cell);
  request.set_part(options.part);
  request.set_gripper(options.gripper);
  if (frame.cloud) {
    v1::PointCloud* cloud = request.mutable_cloud();
    cloud->set_points_xyz_f32(std::move(frame.data));
    cloud->set_normals_xyz_f32(std::move(frame.normals_xyz_f32));
    cloud->set_unit(v1::LENGTH_UNIT_METRE);
    if (frame.in_world) {
      cloud->set_in_world(true);
      for (int i = 0; i < 3; ++i) cloud->add_sensor_origin_w_m(frame.p_WS_m(i));
    }
  } else if (frame.depth) {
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

v1::Pose PoseToProto(const Eigen::Isometry3d& X_AB) {
  v1::Pose pose;
  for (int i = 0; i < 3; ++i) pose.add_position_m(X_AB.translation()(i));
  const Eigen::Quaterniond q(X_AB.linear());
  for (double v : {q.w(), q.x(), q.y(), q.z()}) pose.add_quaternion_wxyz(v);
  return pose;
}

namespace {
// The grasp a report is about: the cell, the reply's part (else the options'), the grasp point and X_WT.
v1::ReportPickOutcomeRequest ReportFor(const CellLoopOptions& options, const v1::PlanPicksResponse& reply,
                                       const v1::Grasp& grasp) {
  v1::ReportPickOutcomeRequest report;
  report.set_cell(options.cell);
  report.set_part(reply.part().empty() ? options.part : reply.part());
  report.set_grasp_point(grasp.grasp_point());
  *report.mutable_x_wt() = grasp.x_wt();
  return report;
}
}  // namespace

v1::ReportPickOutcomeRequest PickOutcomeReport(const CellLoopOptions& options, const v1::PlanPicksResponse& reply,
                                               const v1::Grasp& grasp, bool held) {
  v1::ReportPickOutcomeRequest report = ReportFor(options, reply, grasp);
  report.set_success(held);
  report.set_outcome(held ? v1::PICK_OUTCOME_SUCCEEDED : v1::PICK_OUTCOME_FAILED);
  if (!held) report.set_reason("empty gripper after closing");
  return report;
}

v1::ReportPickOutcomeRequest NotAttemptedReport(const CellLoopOptions& options, const v1::PlanPicksResponse& reply,
                                                const v1::Grasp& grasp, const absl::Status& why) {
  v1::ReportPickOutcomeRequest report = ReportFor(options, reply, grasp);
  report.set_outcome(v1::PICK_OUTCOME_NOT_ATTEMPTED);
  report.set_reason(why.message().empty() ? "move refused by the cell's move check" : std::string(why.message()));
  return report;
}

}  // namespace binpick::cell
