// PlanPicks (2D) through a real binpickd on loopback vs the engine alone in this process, on the same image.
// Run: build/bin/pick_roundtrip_bench   (starts its own binpickd with a temporary database)

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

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
    // The belt's ROI, as the demo's belt cell (data/demo/belt_cell.json): the rails beside the belt are not searched.
    const cv::Rect belt = SyntheticConveyorParams{}.belt_px;
    v1::ImageRect* rect = cc.mutable_cell()->mutable_roi()->mutable_image_rect();
    rect->set_x_px(belt.x);
    rect->set_y_px(belt.y);
    rect->set_width_px(belt.width);
    rect->set_height_px(belt.height);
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

// Made on first use (only a benchmark that runs starts binpickd) and destroyed by main() after the run, which stops
// the binpickd it started: a run must not leave a server behind.
std::unique_ptr<Fixture>& SharedSlot() {
  static std::unique_ptr<Fixture> fixture;
  return fixture;
}

Fixture& Shared() {
  if (!SharedSlot()) SharedSlot() = std::make_unique<Fixture>();
  return *SharedSlot();
}

// User + system CPU seconds `pid` has used so far (/proc/PID/stat fields 14 and 15, in clock ticks).
double ProcessCpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(stat.substr(stat.rfind(')') + 2));  // after "(comm) ": field 3 onwards
  std::string skip;
  for (int i = 3; i < 14; ++i) fields >> skip;
  double utime = 0, stime = 0;
  fields >> utime >> stime;
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// Runs PlanPicks `req` for the benchmark's iterations; reports binpickd's CPU time per call next to the client's.
void RunRoundTrips(benchmark::State& state, const v1::PlanPicksRequest& req) {
  Fixture& f = Shared();
  client::Client c = f.server->NewClient();
  const double server_cpu_before_s = ProcessCpuSeconds(f.server->pid());
  for (auto _ : state) {
    v1::PlanPicksResponse reply;
    const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
    if (!s.ok() || reply.detections_size() != 2) state.SkipWithError("PlanPicks failed");
  }
  const double server_cpu_s = ProcessCpuSeconds(f.server->pid()) - server_cpu_before_s;
  state.counters["server_cpu_ms"] = 1e3 * server_cpu_s / static_cast<double>(std::max<int64_t>(state.iterations(), 1));
}

void BM_PlanPicksRoundTripLoopback(benchmark::State& state) {
  const Fixture& f = Shared();
  v1::PlanPicksRequest req;
  req.set_cell("cells/belt");
  req.mutable_image()->set_data(f.png);
  RunRoundTrips(state, req);
}
BENCHMARK(BM_PlanPicksRoundTripLoopback)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The same round trip with the image sent as raw GRAY8 bytes (no PNG decode in binpickd).
void BM_PlanPicksRoundTripLoopbackGray8(benchmark::State& state) {
  const Fixture& f = Shared();
  v1::PlanPicksRequest req;
  req.set_cell("cells/belt");
  req.mutable_image()->set_data(std::string(reinterpret_cast<const char*>(f.gray.data), f.gray.total()));
  req.mutable_image()->set_encoding(v1::IMAGE_ENCODING_GRAY8);
  req.mutable_image()->set_width_px(f.gray.cols);
  req.mutable_image()->set_height_px(f.gray.rows);
  RunRoundTrips(state, req);
}
BENCHMARK(BM_PlanPicksRoundTripLoopbackGray8)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The peer: the same detection in-process (no PNG decode, no gRPC, no store, no grasps).
void BM_EngineDetectInProcess(benchmark::State& state) {
  Fixture& f = Shared();
  auto part_template = PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 0.00025);
  PlanarDetectionParams params;
  params.roi_px = SyntheticConveyorParams{}.belt_px;  // the cell's ROI, as binpickd uses it
  auto detector = PlanarPartDetector::Create(*part_template, params);
  const cv::Matx33d H_WI = SeedConveyorHomography();
  for (auto _ : state) {
    auto result = detector->Detect(f.gray, H_WI);
    benchmark::DoNotOptimize(result);
  }
}
BENCHMARK(BM_EngineDetectInProcess)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

// benchmark_main would exit without stopping the server; this main stops it once every benchmark has run.
int RunRoundTripBenchmarks(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  SharedSlot().reset();
  return 0;
}

}  // namespace binpick::testing

int main(int argc, char** argv) {
  return binpick::testing::RunRoundTripBenchmarks(argc, argv);
}
