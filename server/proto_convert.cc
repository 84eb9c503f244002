#include "server/proto_convert.h"

#include "absl/strings/str_cat.h"
#include "engine/geometry/rigid_transform.h"

namespace binpick::server {

absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const binpick::v1::Pose& pose, const char* what) {
  return RigidTransformFromPositionQuaternion({pose.position_m().begin(), pose.position_m().end()},
                                              {pose.quaternion_wxyz().begin(), pose.quaternion_wxyz().end()}, what);
}

binpick::v1::Pose PoseToProto(const Eigen::Isometry3d& X_AB) {
  binpick::v1::Pose pose;
  for (double v : PositionOf(X_AB)) pose.add_position_m(v);
  for (double v : QuaternionWxyzOf(X_AB)) pose.add_quaternion_wxyz(v);
  return pose;
}

double MetresPerUnit(binpick::v1::LengthUnit unit) {
  switch (unit) {
    case binpick::v1::LENGTH_UNIT_METRE: return 1.0;
    case binpick::v1::LENGTH_UNIT_MILLIMETRE: return 1e-3;
    case binpick::v1::LENGTH_UNIT_CENTIMETRE: return 1e-2;
    case binpick::v1::LENGTH_UNIT_INCH: return 0.0254;
    default: return 0.0;
  }
}

PartSymmetry PartSymmetryFromProto(const binpick::v1::Symmetry& s) {
  PartSymmetry symmetry;
  if (s.axis_size() == 3) symmetry.axis_O = Eigen::Vector3d(s.axis(0), s.axis(1), s.axis(2)).normalized();
  if (s.kind() == binpick::v1::SYMMETRY_KIND_DISCRETE) {
    symmetry.kind = PartSymmetry::Kind::kDiscrete;
    symmetry.order = s.order();
  } else if (s.kind() == binpick::v1::SYMMETRY_KIND_CONTINUOUS) {
    symmetry.kind = PartSymmetry::Kind::kContinuous;
  }
  return symmetry;
}

absl::StatusOr<std::vector<GraspPointModel>> GraspPointsFromPart(const binpick::v1::Part& part) {
  std::vector<GraspPointModel> models;
  for (const binpick::v1::GraspPoint& g : part.grasp_points()) {
    GraspPointModel m;
    m.name = g.name();
    absl::StatusOr<Eigen::Isometry3d> X_OG = PoseFromProto(g.x_og(), "grasp_point.X_OG");
    if (!X_OG.ok()) return X_OG.status();
    m.X_OG = *X_OG;
    m.priority = g.priority();
    const binpick::v1::Symmetry& s = g.symmetry();
    if (s.axis_size() == 3) m.symmetry.axis_G = Eigen::Vector3d(s.axis(0), s.axis(1), s.axis(2)).normalized();
    switch (s.kind()) {
      case binpick::v1::SYMMETRY_KIND_DISCRETE:
        m.symmetry.kind = GraspSymmetry::Kind::kDiscrete;
        m.symmetry.order = s.order();
        break;
      case binpick::v1::SYMMETRY_KIND_CONTINUOUS:
        m.symmetry.kind = GraspSymmetry::Kind::kContinuous;
        if (s.step_deg() > 0) m.symmetry.step_rad = s.step_deg() * M_PI / 180.0;
        break;
      default:
        break;
    }
    models.push_back(std::move(m));
  }
  return models;
}

cv::Matx33d HomographyFromCalibration(const binpick::v1::Calibration& calibration) {
  cv::Matx33d H_WI = cv::Matx33d::eye();
  for (int i = 0; i < 9 && i < calibration.h_wi_size(); ++i) H_WI(i / 3, i % 3) = calibration.h_wi(i);
  return H_WI;
}

}  // namespace binpick::server
