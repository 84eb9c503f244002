#pragma once
// The simulated 3D bin cell on a real binpickd, as tools/demo.sh sets up demo-bin: parts/l-joint, grippers/pg, the
// demo bin cell (data/demo/bin_cell.json) cells/bin with those defaults, and the synthetic renderer's sensor pose as
// its active SENSOR_TO_WORLD calibration. Shared by the synthetic bin, cloud folder, replay and eye-in-hand tests.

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
#include "tests/e2e/plant_fixture.h"

namespace binpick::testing {

// The synthetic bin of `parts` demo L joints dropped with `seed`.
inline cell::SyntheticBinOptions DemoBinOptions(int parts, uint32_t seed) {
  cell::SyntheticBinOptions o;
  o.mesh_path = DemoFile("l_pipe_joint.obj");
  o.parts = parts;
  o.seed = seed;
  return o;
}

// cells/`id` from the demo bin cell (data/demo/bin_cell.json) with parts/l-joint and grippers/pg as its defaults,
// with the admin client; *created gets it as stored (with its token).
inline absl::Status CreateDemoBinCell(client::Client& c, const std::string& id, binpick::v1::Cell* created) {
  binpick::v1::CreateCellRequest cc;
  cc.set_cell_id(id);
  if (auto s = client::LoadSpecFile(DemoFile("bin_cell.json"), cc.mutable_cell()); !s.ok()) return s;
  cc.mutable_cell()->set_default_part("parts/l-joint");
  cc.mutable_cell()->set_default_gripper("grippers/pg");
  return FromGrpc(c.cells().CreateCell(c.NewContext().get(), cc, created), "CreateCell");
}

// Creates the catalog (CreatePlantCatalog) and cells/bin with the admin client; the cell's token.
inline absl::StatusOr<std::string> SetUpDemoBinCell(client::Client& c) {
  if (auto s = CreatePlantCatalog(c); !s.ok()) return s;
  binpick::v1::Cell cell;
  if (auto s = CreateDemoBinCell(c, "bin", &cell); !s.ok()) return s;
  if (auto s = CreateSensorToWorld(c, "bin", DefaultBinSensorPose(Eigen::Isometry3d::Identity())); !s.ok()) return s;
  return cell.token();
}

}  // namespace binpick::testing
