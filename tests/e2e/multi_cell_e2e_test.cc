// Four cells with their own tokens run pick loops against one binpickd at once (real gRPC, 4 threads):
// every call succeeds, and no cell can read or change another's calibrations or stats. Latencies are printed
// (a figure, not an assertion: machines are shared).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "clients/cpp/pick_commands.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

TEST(MultiCellE2E, FourCellsPickInParallelAndStayIsolated) {
  TempDir dir;
  BinpickdProcess server(dir.file("binpick.db"));
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin = server.NewClient();
  v1::CreatePartRequest cp;
  cp.set_part_id("l-joint");
  *cp.mutable_part() = DemoPart();
  v1::Part part;
  ASSERT_TRUE(admin.parts().CreatePart(admin.NewContext().get(), cp, &part).ok());
  constexpr int kCells = 4;
  std::string tokens[kCells];
  for (int i = 0; i < kCells; ++i) {
    v1::CreateCellRequest cc;
    cc.set_cell_id("cell-" + std::to_string(i));
    cc.mutable_cell()->set_default_part("parts/l-joint");
    v1::Cell cell;
    ASSERT_TRUE(admin.cells().CreateCell(admin.NewContext().get(), cc, &cell).ok());
    tokens[i] = cell.token();
    client::Client own = server.NewClient(tokens[i]);  // each cell calibrates itself
    v1::SolveHomographyRequest sh;
    sh.set_parent(cell.name());
    sh.set_calibration_id("seed");
    // Kept in a variable: a range-for over *ReadPixelPairsCsv(...) would iterate a destroyed temporary.
    const auto pairs = client::ReadPixelPairsCsv(DemoFile("seed_table3_pairs.csv"));
    for (const auto& p : *pairs) *sh.add_pairs() = p;
    v1::Calibration calibration;
    ASSERT_TRUE(own.calibrations().SolveHomography(own.NewContext().get(), sh, &calibration).ok());
  }
  std::string images[kCells];
  for (int i = 0; i < kCells; ++i) {
    SyntheticConveyorParams params;
    params.num_parts = 1 + i % 3;
    std::vector<uchar> png;
    cv::imencode(".png", RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 50 + i)->gray, png);
    images[i].assign(png.begin(), png.end());
  }

  constexpr int kCalls = 25;
  std::vector<double> latency_ms[kCells];
  std::atomic<int> failures{0};
  std::vector<std::thread> loops;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCells; ++i) {
    loops.emplace_back([&, i] {
      client::Client c = server.NewClient(tokens[i]);
      v1::PlanPicksRequest req;
      req.set_cell("cells/cell-" + std::to_string(i));
      req.mutable_image()->set_data(images[i]);
      for (int k = 0; k < kCalls; ++k) {
        v1::PlanPicksResponse reply;
        const auto t0 = std::chrono::steady_clock::now();
        const grpc::Status s = c.picks().PlanPicks(c.NewContext().get(), req, &reply);
        latency_ms[i].push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        if (!s.ok() || reply.detections_size() != 1 + i % 3) ++failures;
      }
    });
  }
  for (auto& t : loops) t.join();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(failures.load(), 0);
  for (int i = 0; i < kCells; ++i) {
    std::sort(latency_ms[i].begin(), latency_ms[i].end());
    std::printf("[ figures  ] cell-%d PlanPicks p50 %.1f ms p99 %.1f ms\n", i, latency_ms[i][kCalls / 2],
                latency_ms[i][kCalls - 1]);
  }
  std::printf("[ figures  ] %d calls from %d cells in %.2f s: %.0f calls/s\n", kCells * kCalls, kCells, wall_s,
              kCells * kCalls / wall_s);

  // Isolation: cell 0's token against cell 1's calibrations, stats and picks.
  client::Client c0 = server.NewClient(tokens[0]);
  v1::ListCalibrationsRequest lk;
  lk.set_parent("cells/cell-1");
  v1::ListCalibrationsResponse calibrations;
  EXPECT_EQ(c0.calibrations().ListCalibrations(c0.NewContext().get(), lk, &calibrations).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  v1::DeleteCalibrationRequest dk;
  dk.set_name("cells/cell-1/calibrations/seed");
  google::protobuf::Empty empty;
  EXPECT_EQ(c0.calibrations().DeleteCalibration(c0.NewContext().get(), dk, &empty).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  v1::GetPickStatsRequest st;
  st.set_cell("cells/cell-1");
  v1::PickStats stats;
  EXPECT_EQ(c0.picks().GetPickStats(c0.NewContext().get(), st, &stats).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  v1::PlanPicksRequest other;
  other.set_cell("cells/cell-1");
  other.mutable_image()->set_data(images[1]);
  v1::PlanPicksResponse reply;
  EXPECT_EQ(c0.picks().PlanPicks(c0.NewContext().get(), other, &reply).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  v1::GetCalibrationRequest gk;
  gk.set_name("cells/cell-1/calibrations/seed");
  v1::Calibration still_there;
  EXPECT_TRUE(admin.calibrations().GetCalibration(admin.NewContext().get(), gk, &still_there).ok());
}

}  // namespace
}  // namespace binpick::testing
