// Deadlines and cancellation in the 3D model build of PlanPicks on a real binpickd (issue #14). The part is a comb
// of thin plates: much surface within a small diameter, so its voting model (PartModel::Build, n^2 pairs) takes
// seconds. A PlanPicks whose deadline passes while it waits for that build answers DEADLINE_EXCEEDED at once and the
// build goes on for the cache (the next PlanPicks finds the model); a cancelled one answers CANCELLED and the build,
// which nobody waits for any more, stops.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"
#include "tests/e2e/plant_fixture.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

// The 12 outward triangles of a box whose corner k is at (k & 1 ? x1 : x0, k & 2 ? y1 : y0, k & 4 ? z1 : z0).
constexpr int kBoxTriangles[12][3] = {{0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}, {0, 1, 5}, {0, 5, 4},
                                      {2, 6, 7}, {2, 7, 3}, {0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}};

// An OBJ (millimetres) of `plates` plates of 60 x 60 x 1 mm, 4 mm apart along x.
std::string CombObj(int plates) {
  std::ostringstream obj;
  for (int p = 0; p < plates; ++p) {
    const double x0 = 4.0 * p, x1 = x0 + 1.0;
    for (int k = 0; k < 8; ++k) {
      obj << "v " << (k & 1 ? x1 : x0) << ' ' << (k & 2 ? 60 : 0) << ' ' << (k & 4 ? 60 : 0) << '\n';
    }
    const int first = 8 * p + 1;  // OBJ counts vertices from 1
    for (const auto& t : kBoxTriangles)
      obj << "f " << first + t[0] << ' ' << first + t[1] << ' ' << first + t[2] << '\n';
  }
  return obj.str();
}

// The plant (cells a and b, tokens[0] and [1]) and parts/comb, on a binpickd logging at info.
struct CombPlant {
  CombPlant() : server(dir.file("p.db"), {"--log-level", "info"}) {
    if (!server.ok()) return;
    client::Client admin = server.NewClient();
    if (!CreatePlantCatalog(admin).ok()) return;
    absl::StatusOr<std::string> made = CreatePlantCell(admin, SharedPlantInputs(), "a");
    if (!made.ok()) return;
    token = *made;
    v1::CreatePartRequest req;
    req.set_part_id("comb");
    *req.mutable_part() = DemoPart();
    req.mutable_part()->mutable_mesh()->set_format(v1::MESH_FORMAT_OBJ);
    req.mutable_part()->mutable_mesh()->set_data(CombObj(6));
    v1::Part out;
    created = admin.parts().CreatePart(admin.NewContext().get(), req, &out).ok();
  }
  bool ok() const { return server.ok() && created; }
  // A 3D PlanPicks of parts/comb for cell a under `context` (from NewClient(token).NewContext()).
  grpc::Status Pick(grpc::ClientContext* context, v1::PlanPicksResponse* reply) const {
    client::Client c = server.NewClient(token);
    v1::PlanPicksRequest req = PlantPickRequest(SharedPlantInputs(), "cells/a", true);
    req.set_part("parts/comb");
    return c.picks().PlanPicks(context, req, reply);
  }
  std::unique_ptr<grpc::ClientContext> Context(std::chrono::milliseconds deadline) const {
    std::unique_ptr<grpc::ClientContext> context = server.NewClient(token).NewContext();
    context->set_deadline(std::chrono::system_clock::now() + deadline);
    return context;
  }
  TempDir dir;
  BinpickdProcess server;
  std::string token;
  bool created = false;
};

// The groups of the first match of `pattern` in `log` (group 0 the whole match), or none.
std::vector<std::string> FirstMatch(const std::string& log, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(log, m, std::regex(pattern))) return {};
  return std::vector<std::string>(m.begin(), m.end());
}

// Polls the server's log until `pattern` matches; its groups, or none after 90 s.
std::vector<std::string> WaitForMatch(const BinpickdProcess& server, const std::string& pattern) {
  for (const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(90);
       std::chrono::steady_clock::now() < until; std::this_thread::sleep_for(std::chrono::milliseconds(10))) {
    if (std::vector<std::string> m = FirstMatch(server.log(), pattern); !m.empty()) return m;
  }
  return {};
}

// Group 1 of WaitForMatch as a number, or -1.
double WaitForNumber(const BinpickdProcess& server, const std::string& pattern) {
  const std::vector<std::string> m = WaitForMatch(server, pattern);
  return m.size() > 1 ? std::stod(m[1]) : -1;
}

// The CPU seconds (user + system) `pid` has used, from /proc/PID/stat; -1 when unreadable.
double ProcessCpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream fields(stat.substr(close + 2));  // field 3 (state) on
  std::string field;
  double utime = -1, stime = -1;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return utime < 0 || stime < 0 ? -1 : (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

constexpr char kBuilt[] = "derived model built: 3D model of parts/comb in ([0-9.]+) ms";

TEST(ModelBuildDeadlineE2E, APlanPicksPastItsDeadlineDoesNotWaitForTheModelBuildWhichGoesOnForTheCache) {
  // First the whole build, for scale (no deadline to speak of): its time and the stages before it.
  double whole_ms = -1, before_ms = 0;
  {
    CombPlant plant;
    ASSERT_TRUE(plant.ok()) << plant.server.log();
    v1::PlanPicksResponse reply;
    const grpc::Status whole = plant.Pick(plant.Context(std::chrono::seconds(90)).get(), &reply);
    ASSERT_TRUE(whole.ok()) << whole.error_code() << " " << whole.error_message();
    for (const v1::StageTiming& t : reply.timings()) {
      if (t.stage() == "resolve" || t.stage() == "decode") {
        before_ms += 1e3 * static_cast<double>(t.duration().seconds()) + 1e-6 * t.duration().nanos();
      }
    }
    whole_ms = WaitForNumber(plant.server, kBuilt);
    ASSERT_GT(whole_ms, 0) << plant.server.log();
  }
  // Then a fresh binpickd (an empty cache) and a client deadline inside the build: 25 % of it after the stages
  // before it.
  CombPlant plant;
  ASSERT_TRUE(plant.ok()) << plant.server.log();
  const auto deadline = std::chrono::milliseconds(static_cast<int64_t>(before_ms + 100 + 0.25 * whole_ms));
  v1::PlanPicksResponse reply;
  const grpc::Status cut = plant.Pick(plant.Context(deadline).get(), &reply);
  EXPECT_EQ(cut.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << cut.error_message();
  const double cut_ms =
      WaitForNumber(plant.server, "method=PlanPicks .* status=DEADLINE_EXCEEDED latency_ms=([0-9.]+)");
  ASSERT_GT(cut_ms, 0) << plant.server.log();
  // The build went on without a caller and stored the model: the next PlanPicks uses it, nothing is built twice.
  const double built_ms = WaitForNumber(plant.server, kBuilt);
  std::printf(
      "comb model: whole build %.0f ms (stages before it %.0f ms); deadline %lld ms: answered after %.0f ms, "
      "the build went on and took %.0f ms\n",
      whole_ms, before_ms, static_cast<long long>(deadline.count()), cut_ms, built_ms);
  EXPECT_LT(cut_ms, before_ms + 100 + 0.6 * whole_ms) << "the call waited for (most of) the build";
  ASSERT_GT(built_ms, 0) << "the build stopped with its caller\n" << plant.server.log();
  EXPECT_GT(built_ms, cut_ms) << "the build was done before the call gave up";
  const grpc::Status next = plant.Pick(plant.Context(std::chrono::seconds(60)).get(), &reply);
  EXPECT_TRUE(next.ok()) << next.error_message();
  const std::string log = plant.server.log();
  const std::regex built(kBuilt);
  const auto builds = std::distance(std::sregex_iterator(log.begin(), log.end(), built), std::sregex_iterator());
  EXPECT_EQ(builds, 1) << log;
}

TEST(ModelBuildDeadlineE2E, ACancelledPlanPicksStopsTheModelBuildNobodyElseWaitsFor) {
  CombPlant plant;
  ASSERT_TRUE(plant.ok()) << plant.server.log();
  std::unique_ptr<grpc::ClientContext> context = plant.Context(std::chrono::seconds(90));
  const double cpu_before = ProcessCpuSeconds(plant.server.pid());
  grpc::Status cancelled;
  std::thread call([&] {
    v1::PlanPicksResponse reply;
    cancelled = plant.Pick(context.get(), &reply);
  });
  // The build runs once binpickd has spent half a CPU second on the call (decoding takes a few ms): cancel there.
  for (const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
       std::chrono::steady_clock::now() < until && ProcessCpuSeconds(plant.server.pid()) < cpu_before + 0.5;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(FirstMatch(plant.server.log(), kBuilt).empty()) << "the build was done before the cancellation";
  context->TryCancel();
  call.join();
  EXPECT_EQ(cancelled.error_code(), grpc::StatusCode::CANCELLED) << cancelled.error_message();
  const double handler_ms = WaitForNumber(plant.server, "method=PlanPicks .* status=CANCELLED latency_ms=([0-9.]+)");
  EXPECT_GT(handler_ms, 0) << plant.server.log();
  // The build stops at its next check and logs itself failed (CANCELLED); a build that ran to its end would not.
  const std::vector<std::string> stopped =
      WaitForMatch(plant.server, "3D model of parts/comb in ([0-9.]+) ms( \\(failed: CANCELLED)?");
  ASSERT_EQ(stopped.size(), 3u) << plant.server.log();
  EXPECT_EQ(stopped[2], " (failed: CANCELLED") << "the build ran to its end: " << stopped[0];
  // And binpickd goes idle: within 5 s a 0.5 s window in which it used under 0.1 CPU s (the build would use 0.5).
  bool idle = false;
  for (int i = 0; i < 10 && !idle; ++i) {
    const double a = ProcessCpuSeconds(plant.server.pid());
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    idle = ProcessCpuSeconds(plant.server.pid()) - a < 0.1;
  }
  EXPECT_TRUE(idle) << "binpickd keeps a core busy after the cancellation";
  std::printf("cancelled PlanPicks: the handler answered after %.0f ms; the build stopped after %s ms\n", handler_ms,
              stopped[1].c_str());
}

}  // namespace
}  // namespace binpick::testing
