// binpick-eval-scan-speed: wall time of whole 3D picks as binpickd runs them for a bin cell (issue 16, the
// laser-scanner path): decode the wire form -> engine/pick's PlanPicks with the cell (bin, X_WS, tilt 60 deg) and
// the demo gripper and grasp points -> ranked grasps. Two inputs of the same scenes, interleaved call by call:
//   depth: the scene as a 16-bit PNG (0.1 mm steps) with intrinsics, decoded as server/pick_convert.cc does;
//   cloud: the same scene's finite points as packed float32 xyz without a grid (a laser scanner with a swivel
//          unit: unorganized), unpacked as the server does.
// Scenes: 640 x 480, N seeded drops (seeds 2000 + k; EVAL_SEED_BASE overrides) of 20 demo L pipe joints into the
// 400 x 300 x 200 mm bin, the sensor 0.58 m above its floor (the bin fills the view, ~240k points), each as dropped
// and settled under gravity (EVAL_PILE=random|settled: one kind only).
//   binpick-eval-scan-speed [scenes, default 10] [calls per scene and input, default 5]
// Prints per input the wall median / p99 / max, the process CPU median, every stage's median (the reply's stage
// clock), calls the detector's budget cut, calls over the 2 s budget and the statuses. Run it pinned to one core
// (`taskset -c 1`); compare two builds by running both in one session, interleaved (docs/recognition-3d.md).
// EVAL_POSES=1 prints each first call's detections (X_WO, mm and quaternion) for diffing two builds;
// EVAL_BUDGET_S sets the detector's budget (0 = production's); EVAL_PREPARE=1 first times the scene preparation
// alone (crop, subsample, normals) on both inputs. Exit code 1 when a scene or a call failed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "engine/cloud/depth_image_cloud.h"
#include "engine/cloud/packed_cloud.h"
#include "engine/cloud/scene_preparation.h"
#include "engine/common/percentile.h"
#include "engine/common/stopwatch.h"
#include "engine/pick/plan_picks.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/bench/grasp_bench_scene.h"
#include "tests/bench/strict_3d_scoring.h"

namespace binpick {
namespace {

constexpr double kDepthScaleM = 1e-4;  // 0.1 mm per depth unit
constexpr double kBudgetS = 2.0;       // the production detection budget (BinDetectionBudgetS)

// The demo part, gripper and grasp points, as binpickd caches them.
struct Demo {
  TriangleMesh part_O = bench::DemoPartMesh_O();
  std::shared_ptr<const PartModel> model = *PartModel::Build(part_O, PartModelParams());
  std::unique_ptr<GripperCollisionModel> gripper = bench::DemoGripper_T();
  std::vector<GraspPointModel> grasp_points = bench::DemoGraspPoints();
};

// One scene in both wire forms.
struct WireScene {
  int seed = 0;
  bool settled = false;  // the drop settled under gravity (SettleInstances) and rendered again
  SyntheticBinScene scene;
  SyntheticBinParams params;
  std::string depth_png;  // 16-bit, kDepthScaleM per unit
  std::string cloud_xyz;  // packed float32, finite points only, metres
  int64_t cloud_points = 0;
};

absl::StatusOr<WireScene> MakeWireScene(const Demo& demo, int seed, bool settled) {
  WireScene w;
  w.seed = seed;
  w.settled = settled;
  w.params.seed = static_cast<uint32_t>(seed);
  w.params.num_instances = 20;
  w.params.X_WS = DefaultBinSensorPose(w.params.X_WB, 0.58);
  absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(demo.part_O, w.params);
  if (!scene.ok()) return scene.status();
  w.scene = std::move(*scene);
  if (settled) {
    if (absl::Status s = eval3d::SettleScene(demo.part_O, w.params, &w.scene); !s.ok()) return s;
  }
  cv::Mat depth_u16(w.scene.depth_m.rows, w.scene.depth_m.cols, CV_16UC1, cv::Scalar(0));
  for (int r = 0; r < depth_u16.rows; ++r) {
    for (int c = 0; c < depth_u16.cols; ++c) {
      const float z = w.scene.depth_m.at<float>(r, c);
      if (std::isfinite(z) && z > 0)
        depth_u16.at<uint16_t>(r, c) = static_cast<uint16_t>(std::lround(z / kDepthScaleM));
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", depth_u16, png)) return absl::InternalError("PNG encoding failed");
  w.depth_png.assign(png.begin(), png.end());
  // The cloud a scanner would send: the same quantised depths, back-projected, the returns only.
  absl::StatusOr<PointCloud> organized = DepthImageToCloud(depth_u16, kDepthScaleM, w.scene.camera);
  if (!organized.ok()) return organized.status();
  std::vector<Eigen::Vector3f> finite;
  for (const Eigen::Vector3f& p : organized->points) {
    if (p.allFinite()) finite.push_back(p);
  }
  w.cloud_points = static_cast<int64_t>(finite.size());
  w.cloud_xyz = PackXyz(finite);
  return w;
}

// The figures of one input over all calls.
struct Figures {
  std::vector<double> wall_ms, cpu_ms;
  std::map<std::string, std::vector<double>> stage_ms;
  std::map<std::string, int> statuses;
  int cut = 0, over_budget = 0, calls = 0, failed = 0;
};

// The request for one call: the decoded scene, the demo part and gripper, the bin cell.
PickRequest CellRequest(const Demo& demo, const WireScene& w, const PointCloud& cloud_S,
                        const std::optional<PinholeCamera>& camera) {
  PickRequest request;
  request.scene.cloud = &cloud_S;
  request.scene.camera = camera;
  request.part.name = "parts/l_pipe_joint";
  request.part.model = demo.model.get();
  request.part.mesh_O = &demo.part_O;
  request.part.grasp_points = demo.grasp_points;
  request.gripper.model = demo.gripper.get();
  request.gripper.X_GT = bench::DemoX_GT();
  PickCell cell;
  cell.bin = CellBin(w.scene.X_WB, w.params.bin_inner_size_m, w.params.bin_wall_thickness_m);
  cell.max_tilt_rad = 60.0 * kDegToRad;  // data/demo/bin_cell.json
  cell.sensor_to_world = SensorToWorldMapping(w.scene.X_WS);
  request.cell = cell;
  if (const char* budget = std::getenv("EVAL_BUDGET_S")) request.options.detection_budget_s = std::atof(budget);
  return request;
}

void PrintPoses(const char* input, int seed, const PickResult& result) {
  for (size_t k = 0; k < result.detections.size(); ++k) {
    const Eigen::Isometry3d& X = result.detections[k].X_WO;
    const Eigen::Quaterniond q(X.linear());
    std::printf("pose %s seed %d det %zu: %.5f %.5f %.5f mm q %.8f %.8f %.8f %.8f\n", input, seed, k,
                1e3 * X.translation().x(), 1e3 * X.translation().y(), 1e3 * X.translation().z(), q.w(), q.x(), q.y(),
                q.z());
  }
}

// One call: decode, PlanPicks; its figures into *f.
void TimedCall(const Demo& demo, const WireScene& w, bool depth, bool print_poses, Figures* f) {
  PickStageClock clock(std::chrono::system_clock::time_point::max());
  const std::clock_t c0 = std::clock();
  const auto t0 = StageClock::now();
  absl::StatusOr<PointCloud> cloud_S;
  std::optional<PinholeCamera> camera;
  if (depth) {
    absl::StatusOr<cv::Mat> image = DecodeDepthImage16(w.depth_png, false, 0, 0);
    cloud_S = image.ok() ? DepthImageToCloud(*image, kDepthScaleM, w.scene.camera) : image.status();
    camera = w.scene.camera;
  } else {
    cloud_S = UnpackXyzCloud(w.cloud_xyz, "", 1.0);
  }
  absl::StatusOr<PickResult> result = cloud_S.ok() && clock.Done("decode").ok()
                                          ? PlanPicks(CellRequest(demo, w, *cloud_S, camera), &clock)
                                          : absl::StatusOr<PickResult>(cloud_S.status());
  const double wall_s = SecondsSince(t0);
  ++f->calls;
  if (!result.ok()) {
    std::printf("seed %d %s: %s\n", w.seed, depth ? "depth" : "cloud", std::string(result.status().message()).c_str());
    ++f->failed;
    return;
  }
  f->wall_ms.push_back(1e3 * wall_s);
  f->cpu_ms.push_back(1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
  for (const PickStageTiming& t : clock.timings()) f->stage_ms[t.stage].push_back(1e3 * t.seconds);
  ++f->statuses[PickStatusName(result->status)];
  f->cut += result->budget_exhausted;
  f->over_budget += wall_s > kBudgetS;
  if (print_poses) PrintPoses(depth ? "depth" : "cloud", w.seed, *result);
  if (wall_s > 0.5 * kBudgetS) {  // the slow calls, stage by stage
    std::printf("slow call: seed %d%s %s, %s, %zu detections, %.0f ms:", w.seed, w.settled ? " settled" : "",
                depth ? "depth" : "cloud", PickStatusName(result->status), result->detections.size(), 1e3 * wall_s);
    for (const PickStageTiming& t : clock.timings()) std::printf(" %s %.0f", t.stage.c_str(), 1e3 * t.seconds);
    std::printf("\n");
  }
}

void PrintFigures(const char* input, const Figures& f) {
  std::printf(
      "%s: %d calls (%d failed), wall median %.1f p99 %.1f max %.1f ms, CPU median %.1f ms; budget cut %d, "
      "over the %.0f s budget %d\n",
      input, f.calls, f.failed, Percentile(f.wall_ms, 0.5), Percentile(f.wall_ms, 0.99),
      f.wall_ms.empty() ? 0.0 : *std::max_element(f.wall_ms.begin(), f.wall_ms.end()), Percentile(f.cpu_ms, 0.5), f.cut,
      kBudgetS, f.over_budget);
  std::printf("  stage medians (p99) ms:");
  for (const auto& [stage, ms] : f.stage_ms) {
    std::printf(" %s %.1f (%.1f)", stage.c_str(), Percentile(ms, 0.5), Percentile(ms, 0.99));
  }
  std::printf("\n  statuses:");
  for (const auto& [status, n] : f.statuses) std::printf(" %s %d", status.c_str(), n);
  std::printf("\n");
}

// EVAL_PREPARE=1: the scene preparation alone (the detector's voxel and the cell's ROI) of one input, its stages.
void PrintPreparation(const Demo& demo, const WireScene& w, bool depth) {
  absl::StatusOr<PointCloud> cloud_S;
  if (depth) {
    absl::StatusOr<cv::Mat> image = DecodeDepthImage16(w.depth_png, false, 0, 0);
    cloud_S = image.ok() ? DepthImageToCloud(*image, kDepthScaleM, w.scene.camera) : image.status();
  } else {
    cloud_S = UnpackXyzCloud(w.cloud_xyz, "", 1.0);
  }
  if (!cloud_S.ok()) return;
  ScenePreparationParams prep;
  prep.roi_S = CellBin(w.scene.X_WB, w.params.bin_inner_size_m, w.params.bin_wall_thickness_m)
                   .Roi_S(w.scene.X_WS, demo.model->diameter_m());
  prep.voxel_size_m = demo.model->sampling_step_m();
  absl::StatusOr<PreparedScene> p = PrepareScene(*cloud_S, prep);
  if (!p.ok()) return;
  std::printf(
      "prepare %s seed %d: %lld -> crop %lld -> voxels %lld -> %zu with normals; crop %.1f subsample %.1f "
      "normals %.1f total %.1f ms\n",
      depth ? "depth" : "cloud", w.seed, static_cast<long long>(p->finite_points),
      static_cast<long long>(p->after_crop), static_cast<long long>(p->after_subsampling), p->cloud_S.size(),
      1e3 * p->crop_s, 1e3 * p->subsample_s, 1e3 * p->normals_s, 1e3 * p->total_s);
}

}  // namespace
}  // namespace binpick

int main(int argc, char** argv) {
  using namespace binpick;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const int num_scenes = argc > 1 ? std::atoi(argv[1]) : 10;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const int seed_base = std::getenv("EVAL_SEED_BASE") ? std::atoi(std::getenv("EVAL_SEED_BASE")) : 2000;
  const bool print_poses = std::getenv("EVAL_POSES") != nullptr;
  const Demo demo;
  std::vector<WireScene> scenes;
  bool failed = false;
  const char* pile = std::getenv("EVAL_PILE");
  const bool random = !pile || std::string(pile) != "settled", settled = !pile || std::string(pile) != "random";
  for (int k = 0; k < num_scenes; ++k) {
    for (const bool settle : {false, true}) {
      if (!(settle ? settled : random)) continue;
      absl::StatusOr<WireScene> w = MakeWireScene(demo, seed_base + k, settle);
      if (!w.ok()) {
        std::printf("seed %d: %s\n", seed_base + k, std::string(w.status().message()).c_str());
        failed = true;
        continue;
      }
      std::printf("seed %d%s: %zu parts, depth PNG %zu bytes, cloud %lld points\n", w->seed, settle ? " settled" : "",
                  w->scene.instances.size(), w->depth_png.size(), static_cast<long long>(w->cloud_points));
      scenes.push_back(*std::move(w));
    }
  }
  if (std::getenv("EVAL_PREPARE")) {
    for (const WireScene& w : scenes) PrintPreparation(demo, w, true), PrintPreparation(demo, w, false);
  }
  Figures depth, cloud;
  for (int r = 0; r < repeats; ++r) {
    for (const WireScene& w : scenes) {
      TimedCall(demo, w, true, print_poses && r == 0, &depth);
      TimedCall(demo, w, false, print_poses && r == 0, &cloud);
    }
  }
  PrintFigures("depth image", depth);
  PrintFigures("unorganized cloud", cloud);
  return failed || depth.failed > 0 || cloud.failed > 0 ? 1 : 0;
}
