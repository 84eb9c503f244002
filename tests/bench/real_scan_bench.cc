// DetectParts on the real scans of Debian's opencv-doc (parasaurolophus_6700.ply in rs1_normals.ply and
// rs22_proc2.ply, millimetres; the file normals are used), one instance asked, the model built once (as the server
// caches it). The per-stage wall-clock seconds of the last run are reported as counters, so a speed-up shows where
// it came from. OpenCV's PPF3DDetector is timed side by side in `binpick-eval-3d 0 0 real` (its training takes
// ~40 s, too long for a benchmark loop). Skipped when opencv-doc is not installed.
#include <benchmark/benchmark.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "engine/cloud/cloud_io.h"
#include "engine/mesh/mesh_import.h"
#include "engine/recognition3d/part_detector.h"

namespace binpick {
namespace {

const std::string kDir = "/usr/share/doc/opencv-doc/examples/surface_matching/data/";

struct Scan {
  std::shared_ptr<const PartModel> model;
  PointCloud cloud_S;
};

const Scan* LoadScan(const std::string& file) {
  std::ifstream f(kDir + "parasaurolophus_6700.ply", std::ios::binary);
  if (!f) return nullptr;
  std::stringstream ss;
  ss << f.rdbuf();
  auto mesh = ImportMesh(ss.str(), MeshFileFormat::kPly, 1e-3);
  auto scene = LoadCloudFile(kDir + file, 1e-3);
  if (!mesh.ok() || !scene.ok()) return nullptr;
  auto model = PartModel::Build(*mesh);
  if (!model.ok()) return nullptr;
  return new Scan{*model, std::move(scene->cloud)};
}

void Detect(benchmark::State& state, const std::string& file) {
  static const Scan* rs1 = LoadScan("rs1_normals.ply");
  static const Scan* rs22 = LoadScan("rs22_proc2.ply");
  const Scan* scan = file == "rs1_normals.ply" ? rs1 : rs22;
  if (scan == nullptr) {
    state.SkipWithError("opencv-doc scans not installed (apt-get install opencv-doc)");
    return;
  }
  DetectionParams params;
  params.max_instances = 1;
  DetectionResult last;
  for (auto _ : state) {
    auto result = DetectParts(*scan->model, scan->cloud_S, params);
    if (!result.ok() || result->detections.empty()) {
      state.SkipWithError("the part was not found");
      return;
    }
    last = *result;
    benchmark::DoNotOptimize(last.detections.data());
  }
  state.counters["points"] = static_cast<double>(last.input_points);
  state.counters["prepare_ms"] = 1e3 * last.prepare_s;
  state.counters["range_ms"] = 1e3 * last.range_image_s;
  state.counters["rank_ms"] = 1e3 * last.ranking_s;
  state.counters["vote_ms"] = 1e3 * last.voting_s;
  state.counters["refine_ms"] = 1e3 * (last.refine_s + last.verify_s);
  state.counters["refs"] = last.references_voted;
}

BENCHMARK_CAPTURE(Detect, rs1, std::string("rs1_normals.ply"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(Detect, rs22, std::string("rs22_proc2.ply"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
}  // namespace binpick
