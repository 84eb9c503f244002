#pragma once
// The simulated 3D bin cell on a real binpickd, as tools/demo.sh sets up demo-bin: parts/l-joint, grippers/pg, the
// demo bin cell (data/demo/bin_cell.json) cells/bin with those defaults, and the synthetic renderer's sensor pose as
// its active SENSOR_TO_WORLD calibration. Shared by the synthetic bin and replay tests.

#include <string>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.grpc.pb.h"
#include "binpick/v1/cells.grpc.pb.h"
#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "clients/cell/synthetic_bin_source.h"
#include "clients/cpp/binpick_client.h"
#include "clients/cpp/resource_files.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {

inline binpick::v1::Pose PoseProto(const Eigen::Isometry3d& X) {
  binpick::v1::Pose pose;
  for (int i = 0; i < 3; ++i) pose.add_position_m(X.translation()(i));
  const Eigen::Quaterniond q(X.linear());
  for (double v : {q.w(), q.x(), q.y(), q.z()}) pose.add_quaternion_wxyz(v);
  return pose;
}

// The synthetic bin of `parts` demo L joints dropped with `seed`.
inline cell::SyntheticBinOptions DemoBinOptions(int parts, uint32_t seed) {
  cell::SyntheticBinOptions o;
  o.mesh_path = DemoFile("l_pipe_joint.obj");
  o.parts = parts;
  o.seed = seed;
  return o;
}

// Creates the catalog and cells/bin with the admin client; the cell's token.
inline absl::StatusOr<std::string> SetUpDemoBinCell(client::Client& c) {
  namespace v1 = binpick::v1;
  const auto check = [](const grpc::Status& s, const char* what) {
    return s.ok() ? absl::OkStatus() : absl::InternalError(std::string(what) + ": " + s.error_message());
  };
  v1::CreatePartRequest cp;
  cp.set_part_id("l-joint");
  *cp.mutable_part() = DemoPart();
  v1::Part part;
  if (auto s = check(c.parts().CreatePart(c.NewContext().get(), cp, &part), "CreatePart"); !s.ok()) return s;
  v1::CreateGripperRequest cg;
  cg.set_gripper_id("pg");
  *cg.mutable_gripper() = DemoGripper();
  if (auto s = client::LoadSpecFile(DemoFile("parallel_gripper.spec.json"), cg.mutable_gripper()); !s.ok()) return s;
  v1::Gripper gripper;
  if (auto s = check(c.grippers().CreateGripper(c.NewContext().get(), cg, &gripper), "CreateGripper"); !s.ok()) {
    return s;
  }
  v1::CreateCellRequest cc;
  cc.set_cell_id("bin");
  if (auto s = client::LoadSpecFile(DemoFile("bin_cell.json"), cc.mutable_cell()); !s.ok()) return s;
  cc.mutable_cell()->set_default_part("parts/l-joint");
  cc.mutable_cell()->set_default_gripper("grippers/pg");
  v1::Cell cell;
  if (auto s = check(c.cells().CreateCell(c.NewContext().get(), cc, &cell), "CreateCell"); !s.ok()) return s;
  v1::CreateCalibrationRequest ck;
  ck.set_parent("cells/bin");
  ck.set_calibration_id("s2w");
  ck.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
  ck.mutable_calibration()->set_active(true);
  *ck.mutable_calibration()->mutable_x_ws() = PoseProto(DefaultBinSensorPose(Eigen::Isometry3d::Identity()));
  v1::Calibration calibration;
  if (auto s = check(c.calibrations().CreateCalibration(c.NewContext().get(), ck, &calibration), "CreateCalibration");
      !s.ok()) {
    return s;
  }
  return cell.token();
}

}  // namespace binpick::testing
