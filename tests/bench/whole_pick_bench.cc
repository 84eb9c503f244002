// A whole 3D pick as binpickd's PlanPicks runs it in the engine (server/pick_service_3d.cc), single thread:
// DetectParts (top 4, the bin ROI as tests/bench/eval_3d.cc gives it) on a 640 x 480 synthetic bin cloud in S,
// then PlanGrasps for the detections in W with the demo gripper (data/demo/parallel_gripper.obj + spec), the demo
// part's stored grasp points (data/demo/l_pipe_joint.grasps.json), the bin as an obstacle and the demo cell's tilt
// limit (60 deg, data/demo/bin_cell.json). Not timed: the part's PPF model and the gripper's collision model (the
// server caches both per resource revision), scene synthesis, decoding. The counters split the time, as means
// over the iterations: detect_cpu_ms / grasps_cpu_ms (this thread's CPU time in DetectParts / in mapping the cloud
// to W + PlanGrasps: what one core spends, robust to a loaded machine) and detect_ms / grasps_ms (wall clock as
// the stages report it themselves).
// Scenes (argument `scene`):
//   0: the README demo bin: 8 L pipe joints in 400 x 300 x 200 mm, sensor 1 m above the floor (binpick-synth bin).
//   1: the same bin with 10 parts and the sensor 0.58 m above the floor: the bin fills the view, ~250k points.
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "engine/grasp/grasp_planner.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/bench/grasp_bench_scene.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

struct PickFixture {
  TriangleMesh part_O;
  std::shared_ptr<const PartModel> model;
  std::unique_ptr<GripperCollisionModel> gripper;
  std::vector<GraspPointModel> grasp_points;
  struct Scene {
    SyntheticBinScene scene;
    PointCloud cloud_S;
    Eigen::AlignedBox3d roi_S;
    int valid_points = 0;
  };
  std::vector<Scene> scenes;

  static PickFixture& Get() {
    static PickFixture* fixture = [] {
      auto* f = new PickFixture;
      f->part_O = bench::DemoPartMesh_O();
      f->model = *PartModel::Build(f->part_O, PartModelParams());
      f->gripper = bench::DemoGripper_T();
      f->grasp_points = bench::DemoGraspPoints();
      for (int s = 0; s < 2; ++s) {
        SyntheticBinParams params;  // the demo bin 400 x 300 x 200 mm
        params.seed = s == 0 ? 1 : 5;
        params.num_instances = s == 0 ? 8 : 10;
        if (s == 1) params.X_WS = DefaultBinSensorPose(params.X_WB, 0.58);
        Scene scene;
        scene.scene = *MakeSyntheticBinScene(f->part_O, params);
        scene.cloud_S = *SyntheticSceneCloud_S(scene.scene);
        scene.valid_points = bench::ValidPoints(scene.cloud_S);
        scene.roi_S = testing_parts::BinInteriorRoi_S(scene.scene.X_WS, scene.scene.X_WB, params.bin_inner_size_m,
                                                      0.005, -0.005);
        f->scenes.push_back(std::move(scene));
      }
      return f;
    }();
    return *fixture;
  }
};

void BM_WholePick(benchmark::State& state) {
  PickFixture& f = PickFixture::Get();
  const PickFixture::Scene& s = f.scenes[state.range(0)];
  DetectionParams dp;
  dp.max_instances = 4;
  dp.roi_S = s.roi_S;
  GraspPlannerParams gp;
  gp.max_tilt_rad = 60.0 * M_PI / 180.0;  // the demo bin cell
  gp.culling = static_cast<RayCulling>(state.range(1));
  const Eigen::Isometry3d& X_WS = s.scene.X_WS;
  double detect_s = 0.0, grasps_s = 0.0, prepare_s = 0.0, detect_cpu_s = 0.0, grasps_cpu_s = 0.0;
  int detections = 0, candidates = 0, grasps = 0;
  for (auto _ : state) {
    const double c0 = ThreadCpuSeconds();
    auto found = DetectParts(*f.model, s.cloud_S, dp);
    const double c1 = ThreadCpuSeconds();
    if (!found.ok()) {
      state.SkipWithError(std::string(found.status().message()).c_str());
      break;
    }
    // As the server: instances in W scored by their inlier fraction, the cloud mapped to W.
    GraspPlannerInput input;
    for (const Detection& d : found->detections) input.instances.push_back({X_WS * d.X_SO, d.inlier_fraction});
    const PointCloud cloud_W = TransformCloud(s.cloud_S, X_WS);
    input.part_mesh_O = &f.part_O;
    input.grasp_points = f.grasp_points;
    input.X_GT = bench::DemoX_GT();
    input.gripper_T = f.gripper.get();
    input.cloud_W = &cloud_W;
    input.p_WS = X_WS.translation();
    input.bin_mesh_W = &s.scene.bin_mesh_W;
    auto plan = PlanGrasps(input, gp);
    const double c2 = ThreadCpuSeconds();
    detect_cpu_s += c1 - c0;
    grasps_cpu_s += c2 - c1;
    if (!plan.ok()) {
      state.SkipWithError(std::string(plan.status().message()).c_str());
      break;
    }
    detect_s += found->total_s;
    grasps_s += plan->stats.total_s;
    prepare_s += plan->stats.prepare_s;
    detections = static_cast<int>(found->detections.size());
    candidates = plan->stats.candidates;
    grasps = static_cast<int>(plan->grasps.size());
  }
  state.counters["valid_pts"] = s.valid_points;
  state.counters["detections"] = detections;
  state.counters["candidates"] = candidates;
  state.counters["grasps"] = grasps;
  const double n = std::max<double>(1.0, static_cast<double>(state.iterations()));
  state.counters["detect_cpu_ms"] = 1e3 * detect_cpu_s / n;
  state.counters["grasps_cpu_ms"] = 1e3 * grasps_cpu_s / n;
  state.counters["detect_ms"] = 1e3 * detect_s / n;
  state.counters["grasps_ms"] = 1e3 * grasps_s / n;
  state.counters["grasp_prep_ms"] = 1e3 * prepare_s / n;
}
// culling 3 = RayCulling::kComponentBounds (the default), 2 = kAngularIndexBounds (the ray test before it).
BENCHMARK(BM_WholePick)
    ->Args({0, 3})->Args({1, 3})->Args({0, 2})->Args({1, 2})
    ->ArgNames({"scene", "culling"})->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace binpick
