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
#include "binpick/v1/picks.grpc.pb.h"
#include "clients/cpp/binpick_client.h"
#include "clients/cpp/pick_commands.h"
#include "clients/cpp/resource_files.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_bin.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "server/proto_convert.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {

// What every simulated cell sends.
struct PlantInputs {
  std::string belt_png;   // 640 x 480, 3 L joints, 2 lamps at noon
  SyntheticBinScene bin;  // 6 L joints in the default 400 x 300 x 200 mm bin, seed 3
  std::string depth_png;  // the bin's depth, 16-bit, 0.1 mm per unit
};

inline PlantInputs RenderPlantInputs() {
  PlantInputs in;
  SyntheticConveyorParams belt;
  belt.lamps = 2;
  belt.time_of_day = TimeOfDay::kNoon;
  belt.num_parts = 3;
  std::vector<uchar> buf;
  cv::imencode(".png", RenderSyntheticConveyorImage(MakeLPipeJointShape(), belt, 42)->gray, buf);
  in.belt_png.assign(buf.begin(), buf.end());
  const TriangleMesh mesh_O = *ImportMesh(DemoPart().mesh().data(), MeshFileFormat::kObj, 1e-3);
  SyntheticBinParams params;
  params.seed = 3;
  params.num_instances = 6;
  in.bin = *MakeSyntheticBinScene(mesh_O, params);
  in.depth_png = *EncodeDepthPng16(in.bin.depth_m, 1e-4);
  return in;
}

// A PlanPicks for `cell` ("cells/x") with the belt image (2D) or the bin depth image (3D); the cell's defaults.
inline binpick::v1::PlanPicksRequest PlantPickRequest(const PlantInputs& in, const std::string& cell, bool three_d) {
  binpick::v1::PlanPicksRequest req;
  req.set_cell(cell);
  if (!three_d) {
    req.mutable_image()->set_data(in.belt_png);
    return req;
  }
  binpick::v1::DepthImage* d = req.mutable_depth_image();
  d->set_data(in.depth_png);
  d->set_fx_px(in.bin.camera.fx_px);
  d->set_fy_px(in.bin.camera.fy_px);
  d->set_cx_px(in.bin.camera.cx_px);
  d->set_cy_px(in.bin.camera.cy_px);
  d->set_depth_scale_m(1e-4);
  return req;
}

inline absl::Status FromGrpc(const grpc::Status& s, const char* what) {
  if (s.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), std::string(what) + ": " + s.error_message());
}

// parts/l-joint and grippers/pg (the demo ones), with the admin client.
inline absl::Status CreatePlantCatalog(client::Client& admin) {
  binpick::v1::CreatePartRequest cp;
  cp.set_part_id("l-joint");
  *cp.mutable_part() = DemoPart();
  binpick::v1::Part part;
  if (auto s = FromGrpc(admin.parts().CreatePart(admin.NewContext().get(), cp, &part), "CreatePart"); !s.ok()) {
    return s;
  }
  binpick::v1::CreateGripperRequest cg;
  cg.set_gripper_id("pg");
  *cg.mutable_gripper() = DemoGripper();
  if (auto s = client::LoadSpecFile(DemoFile("parallel_gripper.spec.json"), cg.mutable_gripper()); !s.ok()) return s;
  binpick::v1::Gripper gripper;
  return FromGrpc(admin.grippers().CreateGripper(admin.NewContext().get(), cg, &gripper), "CreateGripper");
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
  *cell->mutable_bin()->mutable_x_wb() = server::PoseToProto(in.bin.X_WB);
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
  v1::CreateCalibrationRequest ck;
  ck.set_parent("cells/" + id);
  ck.set_calibration_id("s2w");
  ck.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
  ck.mutable_calibration()->set_active(true);
  *ck.mutable_calibration()->mutable_x_ws() = server::PoseToProto(in.bin.X_WS);
  if (auto s = FromGrpc(admin.calibrations().CreateCalibration(admin.NewContext().get(), ck, &calibration),
                        "CreateCalibration");
      !s.ok()) {
    return s;
  }
  return created.token();
}

}  // namespace binpick::testing
