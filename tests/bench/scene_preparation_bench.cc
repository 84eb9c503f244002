// Scene preparation of a typical 640 x 480 synthetic bin (12 L-shaped parts, 1 m above the floor, 0.5 mm noise) at
// the recognizer's voxel size: PCL integral-image normals on every pixel vs pixel-window PCA normals on the kept
// voxels only (the default for organized clouds). Single thread. Prints the kept points and the mean angle between
// the two methods' normals, so a speed-up that costs accuracy shows.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>

#include "engine/cloud/scene_preparation.h"
#include "engine/recognition3d/point_grid.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

struct Fixture {
  PointCloud cloud_S;
  ScenePreparationParams params;

  static const Fixture& Get() {
    static const Fixture* fixture = [] {
      auto* f = new Fixture;
      SyntheticBinParams bp;
      bp.seed = 1000;
      bp.num_instances = 12;
      const SyntheticBinScene scene = *MakeSyntheticBinScene(testing_parts::Elbow(), bp);
      f->cloud_S = *SyntheticSceneCloud_S(scene);
      f->params.voxel_size_m = 0.04 * 0.0968;  // the elbow model's sampling step
      f->params.roi_W = testing_parts::BinInteriorRoi_S(scene.X_WS, scene.X_WB, bp.bin_inner_size_m, 0.005, -0.005);
      return f;
    }();
    return *fixture;
  }
};

void Prepare(benchmark::State& state, NormalMethod method) {
  const Fixture& f = Fixture::Get();
  ScenePreparationParams params = f.params;
  params.normal_method = method;
  size_t kept = 0;
  for (auto _ : state) {
    auto prepared = PrepareScene(f.cloud_S, params);
    kept = prepared->cloud_S.size();
    benchmark::DoNotOptimize(prepared);
  }
  state.counters["points"] = static_cast<double>(kept);
}

void BM_IntegralImageNormals(benchmark::State& state) { Prepare(state, NormalMethod::kIntegralImage); }
void BM_PixelWindowNormals(benchmark::State& state) { Prepare(state, NormalMethod::kPixelWindow); }
BENCHMARK(BM_IntegralImageNormals)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PixelWindowNormals)->Unit(benchmark::kMillisecond);

// Agreement of the two methods: for each pixel-window point, the integral-image point nearest to it.
void BM_NormalAgreement(benchmark::State& state) {
  const Fixture& f = Fixture::Get();
  ScenePreparationParams a = f.params, b = f.params;
  a.normal_method = NormalMethod::kPixelWindow;
  b.normal_method = NormalMethod::kIntegralImage;
  const PreparedScene pa = *PrepareScene(f.cloud_S, a), pb = *PrepareScene(f.cloud_S, b);
  const PointGrid grid(&pb.cloud_S.points, 0.004f);
  double sum_deg = 0.0;
  int n = 0, over_10 = 0;
  for (auto _ : state) {
    sum_deg = 0.0, n = 0, over_10 = 0;
    for (size_t i = 0; i < pa.cloud_S.size(); ++i) {
      const int32_t j = grid.Nearest(pa.cloud_S.points[i], 0.002f);
      if (j < 0) continue;
      const double deg = std::acos(std::clamp(static_cast<double>(pa.cloud_S.normals[i].dot(pb.cloud_S.normals[j])),
                                              -1.0, 1.0)) * 180.0 / M_PI;
      sum_deg += deg;
      over_10 += deg > 10.0;
      ++n;
    }
  }
  state.counters["mean_deg"] = n ? sum_deg / n : 0.0;
  state.counters["share_over_10deg"] = n ? static_cast<double>(over_10) / n : 0.0;
}
BENCHMARK(BM_NormalAgreement)->Iterations(1);

}  // namespace
}  // namespace binpick
