// Replicas (issue #18): several real binpickd processes on one shared database (SQLite in WAL on this machine; a
// PostgreSQL URL is the only change for replicas on several machines), the client's replica list with round_robin,
// health checking and retries, the drain on SIGTERM, and the maximum connection age.

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <future>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/plant_fixture.h"
#include "tests/e2e/replica_checks.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;
using Clock = std::chrono::steady_clock;

client::Client ClientFor(const std::string& address, std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
  client::ClientOptions options;
  options.address = address;
  options.token = kAdminToken;
  options.timeout = timeout;
  return client::Client(options);
}

// utime + stime of a process, in clock ticks.
long CpuTicks(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string field;
  long utime = 0, stime = 0;
  for (int i = 1; in >> field; ++i) {
    if (i == 14) utime = std::stol(field);
    if (i == 15) stime = std::stol(field);
  }
  return utime + stime;
}

int CountMatches(const std::string& text, const std::string& pattern) {
  const std::regex re(pattern);
  return static_cast<int>(std::distance(std::sregex_iterator(text.begin(), text.end(), re), std::sregex_iterator()));
}

v1::PlanPicksResponse Pick(client::Client& c, const v1::PlanPicksRequest& request, grpc::Status* status) {
  v1::PlanPicksResponse reply;
  *status = c.picks().PlanPicks(c.NewContext().get(), request, &reply);
  return reply;
}

TEST(ClientTarget, CommaListsBecomeIpTargetsAndNamesInAListAreRefused) {
  EXPECT_EQ(*client::ChannelTarget("127.0.0.1:1,127.0.0.1:2"), "ipv4:127.0.0.1:1,127.0.0.1:2");
  EXPECT_EQ(*client::ChannelTarget("[::1]:1,[::1]:2"), "ipv6:[::1]:1,[::1]:2");
  EXPECT_EQ(*client::ChannelTarget("dns:///binpickd:50051"), "dns:///binpickd:50051");
  EXPECT_EQ(*client::ChannelTarget("ipv4:10.0.0.1:1,10.0.0.2:1"), "ipv4:10.0.0.1:1,10.0.0.2:1");
  EXPECT_EQ(*client::ChannelTarget("binpickd:50051"), "binpickd:50051");
  const absl::StatusOr<std::string> names = client::ChannelTarget("a:1,b:2");
  ASSERT_FALSE(names.ok());
  EXPECT_NE(names.status().message().find("use one dns:///name:port"), std::string::npos) << names.status();
  EXPECT_FALSE(client::ChannelTarget("127.0.0.1:1,[::1]:2").ok());
  EXPECT_FALSE(client::ChannelTarget("127.0.0.1:1,127.0.0.1").ok());  // no port
  client::ClientOptions options;
  options.address = "127.0.0.1:1,127.0.0.2:1";
  EXPECT_EQ(client::PlaintextWarning(options), "");
  options.address = "127.0.0.1:1,10.0.0.2:1";
  EXPECT_NE(client::PlaintextWarning(options), "");
}

class ReplicasE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(a_.ok()) << a_.log();
    ASSERT_TRUE(b_.ok()) << b_.log();
    client::Client admin = a_.NewClient();
    ASSERT_TRUE(CreatePlantCatalog(admin).ok());
    ASSERT_TRUE(CreatePlantCell(admin, inputs_, "c1").ok());
  }

  TempDir dir_;
  // Two replicas on one database file: a creates and migrates it, then b opens it.
  BinpickdProcess a_{dir_.file("shared.db")};
  BinpickdProcess b_{dir_.file("shared.db"), {"--log-level", "info"}};
  PlantInputs inputs_ = RenderPlantInputs();
};

// DESIGN.md: any replica gives the same answer from the same database. A gripper's TCP offset and a new active
// homography (another belt height) written through replica a are used by the very next PlanPicks on replica b
// (nothing cached by name or revision there).
TEST_F(ReplicasE2E, AGripperAndACalibrationChangedThroughOneReplicaAreUsedByTheNextPickOnAnother) {
  ASSERT_NO_FATAL_FAILURE(ExpectCatalogChangesThroughAAreUsedByB(a_, b_, inputs_));
}

// The replica list: calls go to both replicas; replica a killed with SIGKILL while it computes a 3D PlanPicks: the
// call is retried on b (b logs it with retry_attempt=1) and answers; every later call is served by b.
TEST_F(ReplicasE2E, APlanPicksInFlightOnAKilledReplicaIsRetriedOnTheOtherAndAnswered) {
  client::Client both = ClientFor(a_.address() + "," + b_.address());
  ASSERT_TRUE(both.channel()->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10)));
  // Both subchannels connected and health-checked: calls until b has served two (polled: on a loaded machine the
  // second subchannel may take more than a fixed half second to become ready).
  for (const auto until = Clock::now() + std::chrono::seconds(20);
       CountMatches(b_.log(), "rpc method=ListParts") < 2 && Clock::now() < until;) {
    v1::ListPartsRequest req;
    v1::ListPartsResponse resp;
    ASSERT_TRUE(both.parts().ListParts(both.NewContext().get(), req, &resp).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GE(CountMatches(b_.log(), "rpc method=ListParts"), 2) << "round robin sent nothing to b";
  // A 3D pick takes a second or more here: look which replica spends CPU on it, kill that one mid-call. Several
  // tries, since the other replica may be the one round robin chose (then nothing is killed and we try again).
  const v1::PlanPicksRequest request = PlantPickRequest(inputs_, "cells/c1", true);
  bool killed = false;
  for (int attempt = 0; attempt < 4 && !killed; ++attempt) {
    const long a0 = CpuTicks(a_.pid()), b0 = CpuTicks(b_.pid());
    std::future<grpc::Status> call = std::async(std::launch::async, [&] {
      grpc::Status status;
      Pick(both, request, &status);
      return status;
    });
    // Poll every 10 ms and kill a as soon as it has spent a few clock ticks more than b on this call: a warm 3D
    // pick takes only ~100 ms on a quiet machine, so a fixed wait would often find the call already answered.
    while (!killed && call.wait_for(std::chrono::milliseconds(10)) != std::future_status::ready) {
      const long da = CpuTicks(a_.pid()) - a0, db = CpuTicks(b_.pid()) - b0;
      if (da >= 3 && da > 2 * db + 2) {
        a_.Stop(/*hard=*/true);
        killed = true;
      }
    }
    const grpc::Status status = call.get();
    EXPECT_TRUE(status.ok()) << "attempt " << attempt << ": " << status.error_message();
  }
  ASSERT_TRUE(killed) << "replica a never computed one of four PlanPicks";
  EXPECT_EQ(CountMatches(b_.log(), "rpc method=PlanPicks .*status=OK.* retry_attempt=[0-9]"), 1) << b_.log();
  for (int i = 0; i < 6; ++i) {
    v1::ListPartsRequest req;
    v1::ListPartsResponse resp;
    const grpc::Status s = both.parts().ListParts(both.NewContext().get(), req, &resp);
    EXPECT_TRUE(s.ok()) << i << ": " << s.error_message();
  }
}

v1::ReportPickOutcomeRequest PlantReport(const std::string& report_id, bool success) {
  v1::ReportPickOutcomeRequest report;
  report.set_cell("cells/c1");
  report.set_part("parts/l-joint");
  report.set_grasp_point("arm_x_end");
  *report.mutable_x_wt() = server::PoseToProto(Eigen::Isometry3d(Eigen::Translation3d(0.4, -0.1, 0.01)));
  report.set_success(success);
  report.set_report_id(report_id);
  return report;
}

int64_t Attempts(client::Client& c) {
  v1::GetPickStatsRequest req;
  req.set_cell("cells/c1");
  v1::PickStats stats;
  const grpc::Status s = c.picks().GetPickStats(c.NewContext().get(), req, &stats);
  return s.ok() ? stats.attempts() : -1;
}

grpc::Status Report(client::Client& c, const v1::ReportPickOutcomeRequest& report) {
  v1::ReportPickOutcomeResponse ack;
  return c.picks().ReportPickOutcome(c.NewContext().get(), report, &ack);
}

// ReportPickOutcome is idempotent by its report_id, so the clients' policy retries it: the same report sent to
// both replicas at once (a retry that reached the second while the first stored it) is OK on both and one row, a
// different report under its id is ALREADY_EXISTS; a report cut by a replica killed before it answered (stopped
// with SIGSTOP when the call reaches it, then SIGKILL) is retried on the other and recorded once.
TEST_F(ReplicasE2E, AReportSentToBothReplicasIsOneRowAndOneCutByAKillIsRetriedOnTheOther) {
  client::Client on_a = a_.NewClient(), on_b = b_.NewClient();
  const v1::ReportPickOutcomeRequest report = PlantReport("e2e-both", true);
  std::future<grpc::Status> via_a = std::async(std::launch::async, [&] { return Report(on_a, report); });
  const grpc::Status via_b = Report(on_b, report);
  EXPECT_TRUE(via_b.ok()) << via_b.error_message();
  EXPECT_TRUE(via_a.get().ok());
  EXPECT_TRUE(Report(on_a, report).ok());
  EXPECT_EQ(Attempts(on_b), 1);
  EXPECT_EQ(Report(on_b, PlantReport("e2e-both", false)).error_code(), grpc::StatusCode::ALREADY_EXISTS);

  client::Client both = ClientFor(a_.address() + "," + b_.address());
  ASSERT_TRUE(both.channel()->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10)));
  // Both subchannels ready: reads until one of them was not served by b (so a served it; polled, not a fixed wait).
  const auto reads_on_b = [&, before = CountMatches(b_.log(), "rpc method=GetPickStats")] {
    return CountMatches(b_.log(), "rpc method=GetPickStats") - before;
  };
  int reads = 0;
  for (const auto until = Clock::now() + std::chrono::seconds(20); reads_on_b() >= reads && Clock::now() < until;
       ++reads) {
    ASSERT_GE(Attempts(both), 0);
  }
  ASSERT_LT(reads_on_b(), reads) << "round robin never reached a";
  ASSERT_EQ(kill(a_.pid(), SIGSTOP), 0);
  // Round robin alternates over the ready subchannels: one of the next reports goes to the stopped a and hangs (one
  // on b answers in ms; 10 s is only the bound that tells the two apart on a loaded machine).
  int sent = 0;
  bool cut = false;
  for (const auto until = Clock::now() + std::chrono::seconds(30); !cut && Clock::now() < until;) {
    const v1::ReportPickOutcomeRequest next = PlantReport("e2e-cut-" + std::to_string(sent++), true);
    std::future<grpc::Status> call = std::async(std::launch::async, [&] { return Report(both, next); });
    if (call.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      a_.Stop(/*hard=*/true);
      cut = true;
    }
    const grpc::Status status = call.get();
    EXPECT_TRUE(status.ok()) << sent << ": " << status.error_message();
  }
  ASSERT_TRUE(cut) << "no report reached replica a";
  EXPECT_EQ(Attempts(on_b), 1 + sent);
  EXPECT_EQ(CountMatches(b_.log(), "rpc method=ReportPickOutcome .*status=OK.* retry_attempt=[0-9]"), 1) << b_.log();
}

// (These tests reap binpickd themselves to read its exit code; BinpickdProcess's own Stop afterwards finds no child
// and returns at once.)

// SIGTERM: health turns NOT_SERVING at once (a Watch opened before sees it), a new call is refused UNAVAILABLE
// (retried elsewhere by the client's policy; here there is no elsewhere), the 3D PlanPicks in flight finishes with
// its answer, and binpickd exits 0 as soon as it has, well within --drain-grace-s (the open Watch does not hold
// it).
TEST(ServerDrainE2E, SigtermTurnsHealthNotServingAtOnceLetsTheCallInFlightFinishAndExitsZero) {
  TempDir dir;
  BinpickdProcess server(dir.file("db.sqlite"), {"--drain-grace-s", "20", "--log-level", "info"});
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin = server.NewClient();
  const PlantInputs inputs = RenderPlantInputs();
  ASSERT_TRUE(CreatePlantCatalog(admin).ok());
  ASSERT_TRUE(CreatePlantCell(admin, inputs, "c1").ok());
  auto health = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  grpc::ClientContext watch_context;
  grpc::health::v1::HealthCheckRequest watch_request;
  auto watch = health->Watch(&watch_context, watch_request);
  grpc::health::v1::HealthCheckResponse seen;
  ASSERT_TRUE(watch->Read(&seen));
  EXPECT_EQ(seen.status(), grpc::health::v1::HealthCheckResponse::SERVING);

  std::future<grpc::Status> in_flight = std::async(std::launch::async, [&] {
    grpc::Status status;
    const v1::PlanPicksResponse reply = Pick(admin, PlantPickRequest(inputs, "cells/c1", true), &status);
    return status.ok() && reply.detections_size() == 0 ? grpc::Status(grpc::StatusCode::INTERNAL, "no detection")
                                                       : status;
  });
  // The first 3D pick logs its mesh build first, then builds the PPF and collision models (a few hundred ms) and
  // searches: SIGTERM at that line finds the call running on any machine (a fixed 300 ms sleep did not on a faster
  // CI machine: the pick ended 94 ms after SIGTERM, under the old 0.1 s bound).
  ASSERT_TRUE(server.WaitForLog("derived model built: mesh of parts/l-joint")) << server.log();
  const Clock::time_point t_term = Clock::now();
  ASSERT_EQ(kill(server.pid(), SIGTERM), 0);
  ASSERT_TRUE(watch->Read(&seen)) << "the Watch ended before it said NOT_SERVING";
  EXPECT_EQ(seen.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  EXPECT_LT(Clock::now() - t_term, std::chrono::milliseconds(500));
  v1::ListPartsRequest list;
  v1::ListPartsResponse parts;
  const grpc::Status refused = admin.parts().ListParts(admin.NewContext().get(), list, &parts);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAVAILABLE) << refused.error_message();
  const grpc::Status finished = in_flight.get();
  EXPECT_TRUE(finished.ok()) << finished.error_message();
  int wstatus = 0;
  ASSERT_EQ(waitpid(server.pid(), &wstatus, 0), server.pid());
  const double drain_s = std::chrono::duration<double>(Clock::now() - t_term).count();
  EXPECT_TRUE(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) << server.log();
  EXPECT_LT(drain_s, 15.0) << "the drain waited for the grace period instead of the call";
  std::printf("drain: health NOT_SERVING and exit 0 %.2f s after SIGTERM (PlanPicks in flight answered)\n", drain_s);
  EXPECT_NE(server.log().find("health NOT_SERVING: draining"), std::string::npos) << server.log();
  // It waited for the pick (which was still running at SIGTERM) and cut nothing.
  std::smatch drained;
  const std::string log = server.log();
  ASSERT_TRUE(std::regex_search(log, drained, std::regex("drained in ([0-9.]+) s \\(0 calls cut"))) << log;
  const size_t signal_at = log.find("signal=15 draining");
  const size_t answered_at = log.find("rpc method=PlanPicks");
  ASSERT_NE(answered_at, std::string::npos) << log;
  EXPECT_LT(signal_at, answered_at) << "the pick was answered before SIGTERM, so the drain had nothing to wait for";
  EXPECT_GT(std::stod(drained[1]), 0.0) << log;
}

// A call longer than the grace is cut: binpickd still exits 0 about --drain-grace-s after SIGTERM.
TEST(ServerDrainE2E, ACallLongerThanTheDrainGraceIsCancelledAndTheServerExitsInTime) {
  TempDir dir;
  BinpickdProcess server(dir.file("db.sqlite"), {"--drain-grace-s", "0", "--log-level", "info"});
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin = server.NewClient();
  const PlantInputs inputs = RenderPlantInputs();
  ASSERT_TRUE(CreatePlantCatalog(admin).ok());
  ASSERT_TRUE(CreatePlantCell(admin, inputs, "c1").ok());
  std::future<grpc::Status> in_flight = std::async(std::launch::async, [&] {
    grpc::Status status;
    Pick(admin, PlantPickRequest(inputs, "cells/c1", true), &status);
    return status;
  });
  // The first 3D pick builds the part's and gripper's models (a few hundred ms) before it searches: SIGTERM at its
  // first model line finds it running, and a grace of 0 cuts it.
  ASSERT_TRUE(server.WaitForLog("derived model built: mesh of parts/l-joint")) << server.log();
  const Clock::time_point t_term = Clock::now();
  ASSERT_EQ(kill(server.pid(), SIGTERM), 0);
  int wstatus = 0;
  ASSERT_EQ(waitpid(server.pid(), &wstatus, 0), server.pid());
  const double exit_s = std::chrono::duration<double>(Clock::now() - t_term).count();
  EXPECT_TRUE(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0);
  EXPECT_LT(exit_s, 5.0);
  EXPECT_FALSE(in_flight.get().ok()) << "the pick finished before SIGTERM cut it: the test shows nothing";
}

// The peer (client address:port) of each ListParts in binpickd's log, in order.
std::vector<std::string> Peers(const std::string& log) {
  std::vector<std::string> peers;
  const std::regex re("rpc method=ListParts .* peer=(\\S+) ");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator(); ++it) {
    peers.push_back((*it)[1]);
  }
  return peers;
}

// --max-connection-age-s: the server closes a client's connection after that long (a graceful GOAWAY: a ping, then
// the last stream it takes), the client goes on over a new one (another source port), so a balancer can move it;
// without it the connection stays. An idle client may take one more call on the old connection before it reads
// the GOAWAY, so three calls 3 s apart.
TEST(ServerConnectionE2E, MaxConnectionAgeMovesTheClientToANewConnection) {
  for (const bool aged : {false, true}) {
    TempDir dir;
    std::vector<std::string> flags = {"--log-level", "info"};
    if (aged) flags.insert(flags.end(), {"--max-connection-age-s", "1"});
    BinpickdProcess server(dir.file("db.sqlite"), flags);
    ASSERT_TRUE(server.ok()) << server.log();
    client::Client c = server.NewClient();
    for (int i = 0; i < 3; ++i) {
      if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(3000));
      v1::ListPartsRequest req;
      v1::ListPartsResponse resp;
      ASSERT_TRUE(c.parts().ListParts(c.NewContext().get(), req, &resp).ok());
    }
    const std::vector<std::string> peers = Peers(server.log());
    ASSERT_EQ(peers.size(), 3u) << server.log();
    const std::set<std::string> distinct(peers.begin(), peers.end());
    EXPECT_EQ(distinct.size() > 1, aged) << peers[0] << ", " << peers[1] << ", " << peers[2];
  }
}

}  // namespace
}  // namespace binpick::testing
