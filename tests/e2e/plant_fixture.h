#pragma once
// A small plant for end-to-end and load tests: the demo part and gripper, and cells that can do both a 2D pick
// (a synthetic belt image, the seed's homography) and a 3D pick (a synthetic bin depth image, its sensor -> world
// calibration), each with its own token. Inputs are rendered once and shared read-only.

#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "absl/status/statusor.h"
#include "binpick/v1/calibrations.grpc.pb.h"
#include "binpick/v1/cells.grpc.pb.h"
#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "binpick/v1/picks.grpc.pb.h"
#include "clients/cpp/binpick_client.h"
#include "clients/cpp/pick_commands.h"
#include "clients/cpp/resource_files.h"
#include "engine/geometry/rigid_transform.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_bin.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {

// X_AB as the API's Pose, as binpickd writes one (unit quaternion, w >= 0), without linking the server (cell_tests
// use this fixture too).
inline binpick::v1::Pose PoseProto(const Eigen::Isometry3d& X_AB) {
  binpick::v1::Pose pose;
  for (double v : PositionOf(X_AB)) pose.add_position_m(v);
  for (double v : QuaternionWxyzOf(X_AB)) pose.add_quaternion_wxyz(v);
  return pose;
}

// What every simulated cell sends.
struct PlantInputs {
  std::string belt_png;   // 640 x 480, 3 L joints, 2 lamps at noon
  SyntheticBinScene bin;  // 6 L joints in the default 400 x 300 x 200 mm bin, seed 3
  std::string depth_png;  // the bin's depth, 16-bit, 0.1 mm per unit
};

// `instances` demo L joints dropped with `seed` into the default 400 x 300 x 200 mm bin (SyntheticBinParams).
inline absl::StatusOr<SyntheticBinScene> DemoBinScene(uint32_t seed, int instances) {
  absl::StatusOr<TriangleMesh> mesh_O = ImportMesh(DemoPart().mesh().data(), MeshFileFormat::kObj, 1e-3);
  if (!mesh_O.ok()) return mesh_O.status();
  SyntheticBinParams params;
  params.seed = seed;
  params.num_instances = instances;
  return MakeSyntheticBinScene(*mesh_O, params);
}

// A PlanPicks for `cell` with the scene's depth image (16-bit, 0.1 mm per unit; `depth_png` when already encoded).
inline binpick::v1::PlanPicksRequest DepthPickRequest(const std::string& cell, const SyntheticBinScene& scene,
                                                      const std::string& depth_png = "") {
  binpick::v1::PlanPicksRequest req;
  req.set_cell(cell);
  binpick::v1::DepthImage* d = req.mutable_depth_image();
  d->set_data(depth_png.empty() ? *EncodeDepthPng16(scene.depth_m, 1e-4) : depth_png);
  d->set_fx_px(scene.camera.fx_px);
  d->set_fy_px(scene.camera.fy_px);
  d->set_cx_px(scene.camera.cx_px);
  d->set_cy_px(scene.camera.cy_px);
  d->set_depth_scale_m(1e-4);
  return req;
}

inline PlantInputs RenderPlantInputs() {
  PlantInputs in;
  SyntheticConveyorParams belt;
  belt.lamps = 2;
  belt.time_of_day = TimeOfDay::kNoon;
  belt.num_parts = 3;
  std::vector<uchar> buf;
  cv::imencode(".png", RenderSyntheticConveyorImage(MakeLPipeJointShape(), belt, 42)->gray, buf);
  in.belt_png.assign(buf.begin(), buf.end());
  in.bin = *DemoBinScene(3, 6);
  in.depth_png = *EncodeDepthPng16(in.bin.depth_m, 1e-4);
  return in;
}

// The plant inputs rendered once per test binary (rendering the bin takes a while; the inputs are read-only).
inline const PlantInputs& SharedPlantInputs() {
  static const auto* inputs = new PlantInputs(RenderPlantInputs());
  return *inputs;
}

// A PlanPicks for `cell` ("cells/x") with the belt image (2D) or the bin depth image (3D); the cell's defaults.
inline binpick::v1::PlanPicksRequest PlantPickRequest(const PlantInputs& in, const std::string& cell, bool three_d) {
  if (three_d) return DepthPickRequest(cell, in.bin, in.depth_png);
  binpick::v1::PlanPicksRequest req;
  req.set_cell(cell);
  req.mutable_image()->set_data(in.belt_png);
  return req;
}

inline absl::Status FromGrpc(const grpc::Status& s, const char* what) {
  if (s.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), std::string(what) + ": " + s.error_message());
}

// What CreatePlantCatalog created, as the server stored it.
struct PlantCatalog {
  binpick::v1::Part part;        // parts/l-joint
  binpick::v1::Gripper gripper;  // grippers/pg
};

// parts/l-joint and grippers/pg (the demo ones), with the admin client; *created gets them as stored.
inline absl::Status CreatePlantCatalog(client::Client& admin, PlantCatalog* created) {
  binpick::v1::CreatePartRequest cp;
  cp.set_part_id("l-joint");
  *cp.mutable_part() = DemoPart();
  if (auto s = FromGrpc(admin.parts().CreatePart(admin.NewContext().get(), cp, &created->part), "CreatePart");
      !s.ok()) {
    return s;
  }
  binpick::v1::CreateGripperRequest cg;
  cg.set_gripper_id("pg");
  *cg.mutable_gripper() = DemoGripper();
  if (auto s = client::LoadSpecFile(DemoFile("parallel_gripper.spec.json"), cg.mutable_gripper()); !s.ok()) return s;
  return FromGrpc(admin.grippers().CreateGripper(admin.NewContext().get(), cg, &created->gripper), "CreateGripper");
}

inline absl::Status CreatePlantCatalog(client::Client& admin) {
  PlantCatalog created;
  return CreatePlantCatalog(admin, &created);
}

// cells/`cell_id`'s active SENSOR_TO_WORLD calibration "s2w" with X_WS, with the admin client.
inline absl::Status CreateSensorToWorld(client::Client& admin, const std::string& cell_id,
                                       const Eigen::Isometry3d& X_WS) {
  binpick::v1::CreateCalibrationRequest ck;
  ck.set_parent("cells/" + cell_id);
  ck.set_calibration_id("s2w");
  ck.mutable_calibration()->set_kind(binpick::v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
  ck.mutable_calibration()->set_active(true);
  *ck.mutable_calibration()->mutable_x_ws() = PoseProto(X_WS);
  binpick::v1::Calibration calibration;
  return FromGrpc(admin.calibrations().CreateCalibration(admin.NewContext().get(), ck, &calibration),
                  "CreateCalibration");
}

// A drift check of `cell`: 12 pattern points over the plant's bin as a sensor at X_WS would see them (exact).
inline binpick::v1::VerifySensorToWorldRequest PlantDriftCheck(const std::string& cell, const PlantInputs& in,
                                                               const Eigen::Isometry3d& X_WS) {
  binpick::v1::VerifySensorToWorldRequest req;
  req.mutable_measurement()->set_parent(cell);
  for (int i = 0; i < 12; ++i) {
    const int row = i / 6, column = i % 6;  // 2 rows of 6
    const Eigen::Vector3d p_BQ(-0.15 + 0.06 * column, -0.1 + 0.2 * row, 0.02 + 0.05 * (i % 3));
    const Eigen::Vector3d p_WQ = in.bin.X_WB * p_BQ, p_SQ = X_WS.inverse() * p_WQ;
    binpick::v1::SensorWorldPair* pair = req.mutable_measurement()->add_pairs();
    pair->set_sensor_x_mm(1e3 * p_SQ.x());
    pair->set_sensor_y_mm(1e3 * p_SQ.y());
    pair->set_sensor_z_mm(1e3 * p_SQ.z());
    pair->set_world_x_mm(1e3 * p_WQ.x());
    pair->set_world_y_mm(1e3 * p_WQ.y());
    pair->set_world_z_mm(1e3 * p_WQ.z());
  }
  return req;
}

// cells/`id` with the bin, the homography and the sensor -> world calibration; its token.
inline absl::StatusOr<std::string> CreatePlantCell(client::Client& admin, const PlantInputs& in,
                                                   const std::string& id) {
  namespace v1 = binpick::v1;
  v1::CreateCellRequest cc;
  cc.set_cell_id(id);
  v1::Cell* cell = cc.mutable_cell();
  cell->set_default_part("parts/l-joint");
  cell->set_default_gripper("grippers/pg");
  cell->set_max_tilt_deg(60);
  *cell->mutable_bin()->mutable_x_wb() = PoseProto(in.bin.X_WB);
  for (double v : {0.40, 0.30, 0.20}) cell->mutable_bin()->add_inner_size_m(v);
  cell->mutable_bin()->set_wall_thickness_m(0.01);
  v1::Cell created;
  if (auto s = FromGrpc(admin.cells().CreateCell(admin.NewContext().get(), cc, &created), "CreateCell"); !s.ok()) {
    return s;
  }
  v1::SolveHomographyRequest sh;
  sh.set_parent("cells/" + id);
  sh.set_calibration_id("belt");
  const auto pairs = client::ReadPixelPairsCsv(DemoFile("seed_table3_pairs.csv"));
  if (!pairs.ok()) return pairs.status();
  for (const auto& p : *pairs) *sh.add_pairs() = p;
  v1::Calibration calibration;
  if (auto s = FromGrpc(admin.calibrations().SolveHomography(admin.NewContext().get(), sh, &calibration),
                        "SolveHomography");
      !s.ok()) {
    return s;
  }
  if (auto s = CreateSensorToWorld(admin, id, in.bin.X_WS); !s.ok()) return s;
  return created.token();
}

}  // namespace binpick::testing
