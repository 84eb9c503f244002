// Grasp planning speed, single thread (Google Benchmark; the planner is single-threaded).
//  - BM_Plan1000Candidates250k: the issue's speed case, ">= 1000 grasp candidates against a 250k-point cloud
//    <= 50 ms on one core": a 640 x 480 synthetic bin (the demo bin 400 x 300 x 200 mm, sensor 0.58 m above its
//    floor so the bin fills the view: 243.8k valid points), 10 L pipe joints at their ground-truth poses, the demo
//    gripper, the demo part's 6 grasp points plus their bottom-face twins (the part is upside down as often as
//    not) with the gripper turned about the approach every 30 deg: 12 x 12 = 144 candidate TCP poses per part,
//    1440 in all. One PlanGrasps call per iteration, prepare included (the cloud's rays, index and labels, the bin
//    and held-part scenes). tilt_deg = 180 sends every candidate through the planner's full collision test (cloud
//    ray test with clearance shells, then for the clear ones the bin and the approach and retreat simulation);
//    tilt_deg = 60 is the demo cell's limit. culling: 2 = the ray culling before kComponentBounds, 3 = now.
//  - BM_PlanGrasps: one call on a typical eval bin (6 parts, 640 x 480 at 0.7 m), with the ray
//    culling off / bounds only / angular index + bounds / per component (the default).
//  - BM_RayTest1000Candidates: the raw ray test for 1000 poses on a grid over that bin.
#include <benchmark/benchmark.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "engine/grasp/grasp_planner.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/bench/grasp_bench_scene.h"

namespace binpick {
namespace {

using bench::ReadFile;

struct Fixture {
  TriangleMesh part_O;
  std::unique_ptr<GripperCollisionModel> gripper;
  SyntheticBinScene scene;
  PointCloud cloud_W;
  GraspPlannerInput input;

  static Fixture& Get() {
    static Fixture* fixture = [] {
      auto* f = new Fixture;
      const std::string root = bench::SourceRoot();
      f->part_O = *ImportMesh(ReadFile(root + "/data/demo/l_pipe_joint.obj"), MeshFileFormat::kObj, 1e-3);
      const TriangleMesh gripper_M =
          *ImportMesh(ReadFile(root + "/data/demo/parallel_gripper.obj"), MeshFileFormat::kObj, 1e-3);
      GripperCollisionModelParams params;
      params.contact_zones_B = {
          Eigen::AlignedBox3d(Eigen::Vector3d(-0.0199, -0.016, -0.050), Eigen::Vector3d(0.0199, 0.016, 0.002))};
      f->gripper = std::make_unique<GripperCollisionModel>(
          std::move(*GripperCollisionModel::Build(gripper_M, Eigen::Isometry3d::Identity(), params)));
      SyntheticBinParams scene_params;
      scene_params.seed = 7;
      scene_params.num_instances = 6;
      scene_params.bin_inner_size_m = Eigen::Vector3d(0.24, 0.18, 0.10);
      scene_params.X_WS = DefaultBinSensorPose(scene_params.X_WB, 0.7);
      f->scene = *MakeSyntheticBinScene(f->part_O, scene_params);
      f->cloud_W = TransformCloud(*SyntheticSceneCloud_S(f->scene), f->scene.X_WS);
      for (const auto& inst : f->scene.instances) f->input.instances.push_back({inst.X_WO, 1.0});
      f->input.part_mesh_O = &f->part_O;
      // Top-face grasps every 30 deg about Z_G over the arms: 12 variants x 2 points per instance.
      for (double x_mm : {22.0, -22.0}) {
        GraspPointModel g;
        g.X_OG = Eigen::Translation3d(x_mm > 0 ? 0.022 : -0.022, x_mm > 0 ? -0.022 : 0.022, 0.02) *
                 Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
        g.symmetry.kind = GraspSymmetry::Kind::kContinuous;
        g.symmetry.step_rad = M_PI / 6.0;
        f->input.grasp_points.push_back(g);
      }
      f->input.X_GT = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.01));
      f->input.gripper_T = f->gripper.get();
      f->input.cloud_W = &f->cloud_W;
      f->input.p_WS = f->scene.X_WS.translation();
      f->input.bin_mesh_W = &f->scene.bin_mesh_W;
      return f;
    }();
    return *fixture;
  }
};

// The speed case (see the file comment).
struct Fixture250k {
  TriangleMesh part_O;
  std::unique_ptr<GripperCollisionModel> gripper;
  SyntheticBinScene scene;
  PointCloud cloud_W;
  GraspPlannerInput input;
  int valid_points = 0;

  static Fixture250k& Get() {
    static Fixture250k* fixture = [] {
      auto* f = new Fixture250k;
      f->part_O = bench::DemoPartMesh_O();
      f->gripper = bench::DemoGripper_T();
      SyntheticBinParams scene_params;
      scene_params.seed = 5;
      scene_params.num_instances = 10;
      scene_params.X_WS = DefaultBinSensorPose(scene_params.X_WB, 0.58);
      f->scene = *MakeSyntheticBinScene(f->part_O, scene_params);
      const PointCloud cloud_S = *SyntheticSceneCloud_S(f->scene);
      f->valid_points = bench::ValidPoints(cloud_S);
      f->cloud_W = TransformCloud(cloud_S, f->scene.X_WS);
      for (const auto& inst : f->scene.instances) f->input.instances.push_back({inst.X_WO, 1.0});
      f->input.part_mesh_O = &f->part_O;
      // The stored grasp points, their bottom-face twins (the part maps onto itself under
      // (x, y, z) -> (y, x, 20 mm - z)), each with the wrist turned every 30 deg about the approach.
      const std::vector<GraspPointModel> top = bench::DemoGraspPoints();
      const Eigen::Isometry3d X_OF = Eigen::Translation3d(0.0, 0.0, 0.010) *
                                     Eigen::AngleAxisd(M_PI, Eigen::Vector3d(1, 1, 0).normalized()) *
                                     Eigen::Translation3d(0.0, 0.0, -0.010);
      for (int twin = 0; twin < 2; ++twin) {
        for (GraspPointModel g : top) {
          if (twin) g.X_OG = X_OF * g.X_OG;
          g.symmetry.kind = GraspSymmetry::Kind::kContinuous;
          g.symmetry.axis_G = Eigen::Vector3d::UnitZ();
          g.symmetry.step_rad = M_PI / 6.0;
          f->input.grasp_points.push_back(g);
        }
      }
      f->input.X_GT = bench::DemoX_GT();
      f->input.gripper_T = f->gripper.get();
      f->input.cloud_W = &f->cloud_W;
      f->input.p_WS = f->scene.X_WS.translation();
      f->input.bin_mesh_W = &f->scene.bin_mesh_W;
      return f;
    }();
    return *fixture;
  }
};

// Empty when two plans agree on every grasp (pose, score, clearance) and every rejection (candidate, reason).
std::string PlanDifference(const GraspPlan& a, const GraspPlan& b) {
  if (a.grasps.size() != b.grasps.size() || a.rejections.size() != b.rejections.size()) return "sizes differ";
  for (size_t i = 0; i < a.grasps.size(); ++i) {
    const PlannedGrasp &x = a.grasps[i], &y = b.grasps[i];
    if (x.key.instance != y.key.instance || x.key.grasp_point != y.key.grasp_point || x.key.variant != y.key.variant ||
        x.score != y.score || x.clearance_m != y.clearance_m) {
      return "grasp " + std::to_string(i) + " differs";
    }
  }
  for (size_t i = 0; i < a.rejections.size(); ++i) {
    const RejectedGrasp &x = a.rejections[i], &y = b.rejections[i];
    if (x.key.instance != y.key.instance || x.key.grasp_point != y.key.grasp_point || x.key.variant != y.key.variant ||
        x.reason != y.reason || x.detail != y.detail) {
      return "rejection " + std::to_string(i) + " differs: " + x.detail + " vs " + y.detail;
    }
  }
  return "";
}

void BM_Plan1000Candidates250k(benchmark::State& state) {
  Fixture250k& f = Fixture250k::Get();
  {  // The culling must not change the plan: compared with the previous default (itself unit-tested against
     // kNone and kBounds).
    GraspPlannerParams reference;
    reference.max_tilt_rad = state.range(0) * M_PI / 180.0;
    GraspPlannerParams tested = reference;
    reference.culling = RayCulling::kAngularIndexBounds;
    tested.culling = static_cast<RayCulling>(state.range(1));
    const std::string difference = PlanDifference(*PlanGrasps(f.input, reference), *PlanGrasps(f.input, tested));
    if (!difference.empty()) {
      state.SkipWithError(("the plan differs from RayCulling::kAngularIndexBounds: " + difference).c_str());
      return;
    }
  }
  GraspPlannerParams params;
  params.max_tilt_rad = state.range(0) * M_PI / 180.0;
  params.culling = static_cast<RayCulling>(state.range(1));
  GraspPlan last;
  for (auto _ : state) {
    auto plan = PlanGrasps(f.input, params);
    if (!plan.ok()) state.SkipWithError(std::string(plan.status().message()).c_str());
    last = *plan;
  }
  const auto& s = last.stats;
  state.counters["valid_pts"] = f.valid_points;
  state.counters["candidates"] = s.candidates;
  state.counters["collision_tested"] =
      s.candidates - s.rejected_by_reason[static_cast<int>(GraspRejection::kTilt)] -
      s.rejected_by_reason[static_cast<int>(GraspRejection::kLowConfidence)] -
      s.rejected_by_reason[static_cast<int>(GraspRejection::kNotPlanned)];
  state.counters["accepted"] = s.accepted;
  state.counters["rays_cast"] = static_cast<double>(s.rays_cast);
  state.counters["prepare_ms"] = 1e3 * s.prepare_s;
  state.counters["prep_rays_ms"] = 1e3 * s.prepare_rays_s;
  state.counters["prep_labels_ms"] = 1e3 * s.prepare_labels_s;
  state.counters["prep_scenes_ms"] = 1e3 * s.prepare_scenes_s;
  state.counters["grasp_test_ms"] = 1e3 * s.grasp_test_s;
  state.counters["removal_ms"] = 1e3 * s.removal_s;
}
// culling 2 = RayCulling::kAngularIndexBounds (the planner's ray test before per-component culling), 3 =
// kComponentBounds (the default now). Same plans; the time is the difference.
BENCHMARK(BM_Plan1000Candidates250k)
    ->Args({180, 2})->Args({180, 3})->Args({60, 2})->Args({60, 3})
    ->ArgNames({"tilt_deg", "culling"})->Unit(benchmark::kMillisecond);

void BM_PlanGrasps(benchmark::State& state) {
  Fixture& f = Fixture::Get();
  GraspPlannerParams params;
  params.max_tilt_rad = 60.0 * M_PI / 180.0;
  params.culling = static_cast<RayCulling>(state.range(0));
  GraspPlan last;
  for (auto _ : state) {
    auto plan = PlanGrasps(f.input, params);
    if (!plan.ok()) state.SkipWithError(std::string(plan.status().message()).c_str());
    last = *plan;
  }
  state.counters["candidates"] = last.stats.candidates;
  state.counters["accepted"] = last.stats.accepted;
  state.counters["rays_cast"] = static_cast<double>(last.stats.rays_cast);
  state.counters["prepare_ms"] = 1e3 * last.stats.prepare_s;
  state.counters["cloud_pts"] = static_cast<double>(last.stats.cloud_points);
}
BENCHMARK(BM_PlanGrasps)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->ArgName("culling")->Unit(benchmark::kMillisecond);

// 1000 candidate poses (the gripper over a 10 x 10 grid of the bin, 10 yaws) against the prepared cloud.
void BM_RayTest1000Candidates(benchmark::State& state) {
  Fixture& f = Fixture::Get();
  auto cloud = RayCloud::Build(f.cloud_W, f.input.p_WS);
  std::vector<Eigen::Isometry3d> X_WO;
  for (const auto& inst : f.input.instances) X_WO.push_back(inst.X_WO);
  (void)cloud->LabelInstances(f.part_O, X_WO);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      for (int k = 0; k < 10; ++k) {
        poses.push_back(Eigen::Translation3d(-0.1 + 0.02 * i, -0.08 + 0.016 * j, 0.04) *
                        Eigen::AngleAxisd(k * M_PI / 10, Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
      }
    }
  }
  CloudRayTestOptions options;
  options.culling = static_cast<RayCulling>(state.range(0));
  options.measure_clearance = state.range(1) != 0;
  int64_t collisions = 0, rays = 0;
  for (auto _ : state) {
    collisions = rays = 0;
    for (const auto& X_WT : poses) {
      const CloudRayTestResult r = TestBodyAgainstCloud(*f.gripper, *cloud, X_WT, options);
      collisions += r.collides();
      rays += r.rays_cast;
    }
  }
  state.counters["colliding"] = static_cast<double>(collisions);
  state.counters["rays_cast"] = static_cast<double>(rays);
  state.counters["cloud_pts"] = static_cast<double>(cloud->size());
}
BENCHMARK(BM_RayTest1000Candidates)
    ->Args({0, 0})->Args({1, 0})->Args({2, 0})->Args({2, 1})->Args({3, 0})->Args({3, 1})
    ->ArgNames({"culling", "clearance"})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace binpick
