#pragma once
// Shared set-up of the engine/pick tests: the demo part (data/demo/l_pipe_joint.obj, its grasp points), its voting
// model, the demo parallel gripper (tests/bench/grasp_bench_scene.h), synthetic bins of it (the demo's 400 x 300 x
// 200 mm bin, sensor 1 m above) and the cell that goes with them, and conveyor images with a 2D detector. Built
// once per test binary on first use (not thread-safe). Units SI.

#include <chrono>
#include <map>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "engine/pick/pick_request.h"
#include "engine/pick/pick_stage_clock.h"
#include "engine/recognition2d/part_template_2d.h"
#include "engine/recognition3d/part_model.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_bin.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "tests/bench/grasp_bench_scene.h"

namespace binpick::pick_test {

// The demo part's mesh and voting model (the server's defaults: PartModelParams{}, no symmetry).
struct DemoPart {
  TriangleMesh mesh_O;
  std::shared_ptr<const PartModel> model;
  std::vector<GraspPointModel> grasp_points;
};

inline const DemoPart& Demo() {
  static const DemoPart* demo = [] {
    auto* d = new DemoPart{bench::DemoPartMesh_O(), nullptr, bench::DemoGraspPoints()};
    absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(d->mesh_O, PartModelParams{});
    EXPECT_TRUE(model.ok()) << model.status();
    if (model.ok()) d->model = *model;
    return d;
  }();
  return *demo;
}

inline const GripperCollisionModel& DemoGripper() {
  static const GripperCollisionModel* gripper = bench::DemoGripper_T().release();
  return *gripper;
}

// A synthetic bin of `instances` copies of `mesh_O` (default: the demo part), as binpick-synth renders it.
inline SyntheticBinScene MakeBin(int instances, uint32_t seed, const TriangleMesh* mesh_O = nullptr) {
  SyntheticBinParams params;
  params.num_instances = instances;
  params.seed = seed;
  absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(mesh_O ? *mesh_O : Demo().mesh_O, params);
  EXPECT_TRUE(scene.ok()) << scene.status();
  return scene.ok() ? *std::move(scene) : SyntheticBinScene{};
}

// The demo bin of 8 parts (seed 7, as tools/demo.sh) and its cloud in S, rendered once.
struct DemoBin {
  SyntheticBinScene scene;
  PointCloud cloud_S;
};
inline const DemoBin& DemoBinOf8() {
  static const DemoBin* bin = [] {
    auto* b = new DemoBin{MakeBin(8, 7), {}};
    absl::StatusOr<PointCloud> cloud = SyntheticSceneCloud_S(b->scene);
    EXPECT_TRUE(cloud.ok()) << cloud.status();
    if (cloud.ok()) b->cloud_S = *std::move(cloud);
    return b;
  }();
  return *bin;
}

// The cell of a synthetic bin: its bin (as data/demo/bin_cell.json), the renderer's X_WS as the calibration.
inline PickCell BinCellOf(const SyntheticBinScene& scene) {
  PickCell cell;
  cell.bin.emplace(scene.X_WB, SyntheticBinParams{}.bin_inner_size_m, SyntheticBinParams{}.bin_wall_thickness_m);
  cell.max_tilt_rad = 60.0 * kDegToRad;
  cell.sensor_to_world = SensorToWorldMapping(scene.X_WS);
  return cell;
}

// A 3D request for cloud_S with the demo part and (optionally) the demo gripper; pointers into the arguments.
inline PickRequest BinRequest(const PointCloud& cloud_S, std::optional<PickCell> cell, bool with_gripper) {
  PickRequest request;
  request.scene.cloud = &cloud_S;
  request.part.name = "parts/demo-l-joint";
  request.part.grasp_points = Demo().grasp_points;
  request.part.model = Demo().model.get();
  request.part.mesh_O = &Demo().mesh_O;
  if (with_gripper) request.gripper.model = &DemoGripper();
  request.gripper.X_GT = bench::DemoX_GT();
  request.cell = std::move(cell);
  return request;
}

// A 3D request for cloud_S of the elbow with its model and mesh, no grasp points, gripper or cell; pointers into the
// arguments.
inline PickRequest ElbowRequest(const PointCloud& cloud_S, const PartModel& model, const TriangleMesh& mesh_O) {
  PickRequest request;
  request.scene.cloud = &cloud_S;
  request.part.name = "parts/elbow";
  request.part.model = &model;
  request.part.mesh_O = &mesh_O;
  return request;
}

// A clock without a deadline that matters (a minute).
inline PickStageClock MinuteClock() { return PickStageClock(std::chrono::system_clock::now() + std::chrono::minutes(1)); }

// The 2D detector of the L joint shape (template from its mesh at the server's 0.25 mm per pixel).
inline PlanarPartDetector LJointDetector(const PlanarDetectionParams& params) {
  absl::StatusOr<PartTemplate2d> t = PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 0.00025);
  EXPECT_TRUE(t.ok()) << t.status();
  absl::StatusOr<PlanarPartDetector> detector = PlanarPartDetector::Create(*t, params);
  EXPECT_TRUE(detector.ok()) << detector.status();
  return *std::move(detector);
}

// The demo belt cell: the belt's ROI and the seed's homography, the belt plane at z = 0.
inline PickCell BeltCell() {
  PickCell cell;
  cell.roi_px = SyntheticConveyorParams{}.belt_px;
  cell.H_WI = SeedConveyorHomography();
  return cell;
}

}  // namespace binpick::pick_test
