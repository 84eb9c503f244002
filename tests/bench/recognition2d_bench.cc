// Google Benchmark of PlanarPartDetector::Detect on synthetic 640 x 480 conveyor images (one core: OpenCV's
// thread pool is switched off). Run: build/bin/recognition2d_bench (target name from tests/bench/CMakeLists.txt).
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "engine/recognition2d/planar_part_detector.h"
#include "engine/sim/synthetic_conveyor_image.h"

namespace binpick {
namespace {

void BM_DetectLJoint(benchmark::State& state) {
  cv::setNumThreads(1);
  const PlanarShape shape = MakeLPipeJointShape();
  SyntheticConveyorParams sp;
  sp.lamps = static_cast<int>(state.range(0));
  sp.time_of_day = static_cast<TimeOfDay>(state.range(1));
  sp.conditions.touching_pairs = static_cast<int>(state.range(2));  // issue 17: one blob of two parts in contact
  sp.conditions.contact = true;
  auto img = RenderSyntheticConveyorImage(shape, sp, 42);
  auto tmpl = PartTemplate2d::FromMesh(shape.mesh_O, 0.00025);
  PlanarDetectionParams params;
  params.roi_px = sp.belt_px;
  auto detector = PlanarPartDetector::Create(*tmpl, params);
  if (!img.ok() || !tmpl.ok() || !detector.ok()) {
    state.SkipWithError("setup failed");
    return;
  }
  const cv::Matx33d H_WI = SeedConveyorHomography();
  size_t found = 0;
  for (auto _ : state) {
    auto res = detector->Detect(img->gray, H_WI);
    found += res.ok() ? res->detections.size() : 0;
    benchmark::DoNotOptimize(res);
  }
  state.counters["detections_per_image"] = static_cast<double>(found) / state.iterations();
}
// Args: lamps, time of day, touching pairs (in contact) besides the part placed apart.
BENCHMARK(BM_DetectLJoint)
    ->Args({4, 1, 0})
    ->Args({1, 2, 0})
    ->Args({2, 0, 0})
    ->Args({4, 1, 1})
    ->Args({1, 2, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace binpick
