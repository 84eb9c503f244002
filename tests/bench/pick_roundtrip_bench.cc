// PlanPicks (2D) through a real binpickd on loopback vs the engine alone in this process, on the same image.
// Run: build/bin/pick_roundtrip_bench   (starts its own binpickd with a temporary database)

#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>

#include "clients/cpp/pick_commands.h"
#include "engine/recognition2d/planar_part_detector.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

struct Fixture {
  TempDir dir;
  std::unique_ptr<BinpickdProcess> server;
  std::string png;
  cv::Mat gray;
  Fixture() {
    server = std::make_unique<BinpickdProcess>(dir.file("bench.db"));
    client::Client c = server->NewClient();
    v1::CreatePartRequest cp;
    cp.set_part_id("l-joint");
    *cp.mutable_part() = DemoPart();
    v1::Part part;
    c.parts().CreatePart(c.NewContext().get(), cp, &part);
    v1::CreateCellRequest cc;
    cc.set_cell_id("belt");
    cc.mutable_cell()->set_default_part("parts/l-joint");
    v1::Cell cell;
    c.cells().CreateCell(c.NewContext().get(), cc, &cell);
    v1::SolveHomographyRequest sh;
    sh.set_parent("cells/belt");
    sh.set_calibration_id("seed");
    // Kept in a variable: a range-for over *ReadPixelPairsCsv(...) would iterate a destroyed temporary.
    const auto pairs = client::ReadPixelPairsCsv(DemoFile("seed_table3_pairs.csv"));
    for (const auto& p : *pairs) *sh.add_pairs() = p;
    v1::Calibration calibration;
    c.calibrations().SolveHomography(c.NewContext().get(), sh, &calibration);
    SyntheticConveyorParams params;
    params.lamps = 2;
    params.time_of_day = TimeOfDay::kNoon;
    params.num_parts = 2;
    gray = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 42)->gray;
    std::vector<uchar> buf;
    cv::imencode(".png", gray, buf);
    png.assign(buf.begin(), buf.end());
  }
};

Fixture& Shared() {
  static Fixture* fixture = new Fixture();
  return *fixture;
}

void BM_PlanPicksRoundTripLoopback(benchmark::State& state) {
  Fixture& f = Shared();
  client::Client c = f.server->NewClient();
  v1::PlanPicksRequest req;
  req.set_cell("cells/belt");
  req.mutable_image()->set_data(f.png);
  for (auto _ : state) {
    v1::PlanPicksResponse reply;
    const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
    if (!s.ok() || reply.detections_size() != 2) state.SkipWithError("PlanPicks failed");
  }
}
BENCHMARK(BM_PlanPicksRoundTripLoopback)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The same round trip with the image sent as raw GRAY8 bytes (no PNG decode in binpickd).
void BM_PlanPicksRoundTripLoopbackGray8(benchmark::State& state) {
  Fixture& f = Shared();
  client::Client c = f.server->NewClient();
  v1::PlanPicksRequest req;
  req.set_cell("cells/belt");
  req.mutable_image()->set_data(std::string(reinterpret_cast<const char*>(f.gray.data), f.gray.total()));
  req.mutable_image()->set_encoding(v1::IMAGE_ENCODING_GRAY8);
  req.mutable_image()->set_width_px(f.gray.cols);
  req.mutable_image()->set_height_px(f.gray.rows);
  for (auto _ : state) {
    v1::PlanPicksResponse reply;
    const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
    if (!s.ok() || reply.detections_size() != 2) state.SkipWithError("PlanPicks failed");
  }
}
BENCHMARK(BM_PlanPicksRoundTripLoopbackGray8)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The peer: the same detection in-process (no PNG decode, no gRPC, no store).
void BM_EngineDetectInProcess(benchmark::State& state) {
  Fixture& f = Shared();
  auto part_template = PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 0.00025);
  auto detector = PlanarPartDetector::Create(*part_template);
  const cv::Matx33d H_WI = SeedConveyorHomography();
  for (auto _ : state) {
    auto result = detector->Detect(f.gray, H_WI);
    benchmark::DoNotOptimize(result);
  }
}
BENCHMARK(BM_EngineDetectInProcess)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace binpick::testing
