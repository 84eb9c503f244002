// binpickd on PostgreSQL end to end (issue #18): the demo 2D and 3D picks answer exactly as on SQLite, and a
// SQLite catalog moved with `binpick admin export/import` compares equal revision by revision, its cell tokens
// still valid and its cells' last drift verdicts kept; health NOT_SERVING and calls UNAVAILABLE while PostgreSQL
// is down under a running binpickd, and back to SERVING with working picks once it is up again. The PostgreSQL
// server is started by the test (tests/server/postgres_fixture.h).

#include <sys/wait.h>

#include <chrono>
#include <memory>
#include <optional>
#include <thread>

#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/grpcpp.h>

#include <gtest/gtest.h>

#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "server/store/store.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/plant_fixture.h"
#include "tests/e2e/replica_checks.h"
#include "tests/server/postgres_fixture.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;
using google::protobuf::util::MessageDifferencer;

class PostgresE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    bool installed = false;
    PostgresServer* pg = SharedPostgres(&why, &installed);
    if (!installed) GTEST_SKIP() << "PostgreSQL backend not tested: " << why;
    ASSERT_NE(pg, nullptr) << why;
    absl::StatusOr<std::string> uri = pg->CreateDatabase();
    ASSERT_TRUE(uri.ok()) << uri.status();
    uri_ = *uri;
  }

  // The answer of a PlanPicks without what varies from call to call (timings).
  static absl::StatusOr<v1::PlanPicksResponse> Pick(const BinpickdProcess& server, const std::string& token,
                                                    const v1::PlanPicksRequest& request) {
    client::Client c = server.NewClient(token);
    v1::PlanPicksResponse reply;
    if (auto s = FromGrpc(c.picks().PlanPicks(c.NewContext().get(), request, &reply), "PlanPicks"); !s.ok()) return s;
    reply.clear_timings();
    return reply;
  }

  std::string uri_;
  TempDir dir_;
};

TEST_F(PostgresE2E, The2dAnd3dDemoPicksAnswerExactlyAsOnSqlite) {
  BinpickdProcess on_pg(uri_), on_sqlite(dir_.file("binpick.db"));
  ASSERT_TRUE(on_pg.ok()) << on_pg.log();
  ASSERT_TRUE(on_sqlite.ok()) << on_sqlite.log();
  const PlantInputs in = RenderPlantInputs();
  std::string tokens[2];
  const BinpickdProcess* servers[2] = {&on_pg, &on_sqlite};
  for (int i = 0; i < 2; ++i) {
    client::Client admin = servers[i]->NewClient();
    ASSERT_TRUE(CreatePlantCatalog(admin).ok());
    absl::StatusOr<std::string> token = CreatePlantCell(admin, in, "c1");
    ASSERT_TRUE(token.ok()) << token.status();
    tokens[i] = *token;
  }
  for (const bool three_d : {false, true}) {
    absl::StatusOr<v1::PlanPicksResponse> pg = Pick(on_pg, tokens[0], PlantPickRequest(in, "cells/c1", three_d));
    absl::StatusOr<v1::PlanPicksResponse> sqlite =
        Pick(on_sqlite, tokens[1], PlantPickRequest(in, "cells/c1", three_d));
    ASSERT_TRUE(pg.ok()) << pg.status();
    ASSERT_TRUE(sqlite.ok()) << sqlite.status();
    EXPECT_EQ(pg->status(), v1::PICK_STATUS_GRASPS_FOUND) << (three_d ? "3D" : "2D");
    EXPECT_GE(pg->grasps_size(), 1) << (three_d ? "3D" : "2D");
    std::string differences;
    MessageDifferencer differ;
    differ.ReportDifferencesToString(&differences);
    EXPECT_TRUE(differ.Compare(*pg, *sqlite)) << (three_d ? "3D: " : "2D: ") << differences;
  }
}

// Every revision of every part, gripper, cell and calibration of `server`, by name and revision.
std::map<std::string, std::string> AllRevisions(const BinpickdProcess& server) {
  client::Client c = server.NewClient();
  std::map<std::string, std::string> out;
  v1::Part part;
  for (int64_t r = 1; c.parts().GetPart(c.NewContext().get(), [&] {
         v1::GetPartRequest q; q.set_name("parts/l-joint"); q.set_revision(r); q.set_view(v1::VIEW_FULL); return q;
       }(), &part).ok(); ++r) {
    out["parts/l-joint@" + std::to_string(r)] = part.SerializeAsString();
  }
  v1::Gripper gripper;
  for (int64_t r = 1; c.grippers().GetGripper(c.NewContext().get(), [&] {
         v1::GetGripperRequest q; q.set_name("grippers/pg"); q.set_revision(r); q.set_view(v1::VIEW_FULL); return q;
       }(), &gripper).ok(); ++r) {
    out["grippers/pg@" + std::to_string(r)] = gripper.SerializeAsString();
  }
  v1::Cell cell;
  for (int64_t r = 1; c.cells().GetCell(c.NewContext().get(), [&] {
         v1::GetCellRequest q; q.set_name("cells/c1"); q.set_revision(r); return q;
       }(), &cell).ok(); ++r) {
    out["cells/c1@" + std::to_string(r)] = cell.SerializeAsString();
  }
  for (const char* name : {"cells/c1/calibrations/belt", "cells/c1/calibrations/s2w"}) {
    v1::Calibration calibration;
    for (int64_t r = 1; c.calibrations().GetCalibration(c.NewContext().get(), [&] {
           v1::GetCalibrationRequest q; q.set_name(name); q.set_revision(r); return q;
         }(), &calibration).ok(); ++r) {
      out[std::string(name) + "@" + std::to_string(r)] = calibration.SerializeAsString();
    }
  }
  return out;
}

// A failed grasp of cell c1 as binpick-cell reports it, with its report_id.
v1::ReportPickOutcomeRequest SlippedReport() {
  v1::ReportPickOutcomeRequest report;
  report.set_cell("cells/c1");
  report.set_part("parts/l-joint");
  report.set_grasp_point("arm_x_end");
  report.set_success(false);
  report.set_reason("slipped");
  for (double v : {0.1, 0.2, 0.3}) report.mutable_x_wt()->add_position_m(v);
  for (double v : {1.0, 0.0, 0.0, 0.0}) report.mutable_x_wt()->add_quaternion_wxyz(v);
  report.set_report_id("0123456789abcdef-1");
  return report;
}

// Second and third revisions of the part, the cell and a calibration; one reported outcome.
void MakeRevisions(const BinpickdProcess& server, const std::string& cell_token) {
  client::Client c = server.NewClient();
  for (const char* name : {"Elbow", "Elbow joint"}) {
    v1::UpdatePartRequest up;
    up.mutable_part()->set_name("parts/l-joint");
    up.mutable_part()->set_display_name(name);
    up.mutable_update_mask()->add_paths("display_name");
    v1::Part part;
    ASSERT_TRUE(c.parts().UpdatePart(c.NewContext().get(), up, &part).ok());
    v1::UpdateCellRequest uc;
    uc.mutable_cell()->set_name("cells/c1");
    uc.mutable_cell()->set_display_name(name);
    uc.mutable_update_mask()->add_paths("display_name");
    v1::Cell cell;
    ASSERT_TRUE(c.cells().UpdateCell(c.NewContext().get(), uc, &cell).ok());
  }
  v1::GetCalibrationRequest get;
  get.set_name("cells/c1/calibrations/s2w");
  v1::Calibration calibration;
  ASSERT_TRUE(c.calibrations().GetCalibration(c.NewContext().get(), get, &calibration).ok());
  calibration.mutable_x_ws()->set_position_m(0, calibration.x_ws().position_m(0) + 0.001);
  v1::UpdateCalibrationRequest uk;
  *uk.mutable_calibration() = calibration;
  uk.mutable_update_mask()->add_paths("x_ws");
  ASSERT_TRUE(c.calibrations().UpdateCalibration(c.NewContext().get(), uk, &calibration).ok());
  client::Client cell = server.NewClient(cell_token);
  v1::ReportPickOutcomeResponse reported;
  const grpc::Status s = cell.picks().ReportPickOutcome(cell.NewContext().get(), SlippedReport(), &reported);
  ASSERT_TRUE(s.ok()) << s.error_message();
}

TEST_F(PostgresE2E, ASqliteCatalogExportedAndImportedIntoPostgresComparesEqualAndItsTokensStillWork) {
  const PlantInputs in = RenderPlantInputs();
  std::string token;
  std::map<std::string, std::string> before;
  v1::CalibrationDrift drift;  // the cell's last drift check on the old server
  const std::string file = dir_.file("catalog.json");
  const auto cli = [](const BinpickdProcess& server, const std::string& args) {
    return RunCommand(std::string(BINPICK_CLI_PATH) + " --server " + server.address() + " --token " + kAdminToken +
                      " " + args);
  };
  {
    BinpickdProcess old_server(dir_.file("binpick.db"));
    ASSERT_TRUE(old_server.ok()) << old_server.log();
    client::Client admin = old_server.NewClient();
    ASSERT_TRUE(CreatePlantCatalog(admin).ok());
    absl::StatusOr<std::string> created = CreatePlantCell(admin, in, "c1");
    ASSERT_TRUE(created.ok()) << created.status();
    token = *created;
    MakeRevisions(old_server, token);
    client::Client cell = old_server.NewClient(token);
    const grpc::Status verified = cell.calibrations().VerifySensorToWorld(
        cell.NewContext().get(), PlantDriftCheck("cells/c1", in, in.bin.X_WS), &drift);
    ASSERT_TRUE(verified.ok()) << verified.error_message();
    before = AllRevisions(old_server);
    const CommandResult exported = cli(old_server, "admin export --out " + file);
    ASSERT_EQ(exported.exit_code, 0) << exported.out;
  }
  EXPECT_EQ(before.count("parts/l-joint@3"), 1u);
  EXPECT_EQ(before.count("cells/c1@3"), 1u);
  EXPECT_EQ(before.count("cells/c1/calibrations/s2w@2"), 1u);

  BinpickdProcess new_server(uri_);
  ASSERT_TRUE(new_server.ok()) << new_server.log();
  const CommandResult imported = cli(new_server, "admin import --in " + file);
  ASSERT_EQ(imported.exit_code, 0) << imported.out;
  EXPECT_NE(imported.out.find("5 resources"), std::string::npos) << imported.out;
  EXPECT_NE(imported.out.find("1 drift verdicts"), std::string::npos) << imported.out;
  {  // The cell's last drift verdict (the web console's overview shows it) came along with its figures.
    absl::StatusOr<std::unique_ptr<store::Store>> db = store::Store::Open({uri_});
    ASSERT_TRUE(db.ok()) << db.status();
    absl::StatusOr<std::optional<store::DriftVerdict>> verdict = (*db)->LastDriftVerdict("cells/c1");
    ASSERT_TRUE(verdict.ok()) << verdict.status();
    ASSERT_TRUE(verdict->has_value()) << "the drift verdict of cells/c1 was not imported";
    EXPECT_EQ((*verdict)->calibration, drift.calibration());
    EXPECT_EQ((*verdict)->calibration_revision, drift.calibration_revision());
    EXPECT_NEAR(1e3 * (*verdict)->translation_m, drift.translation_mm(), 1e-9);
    EXPECT_NEAR(1e3 * (*verdict)->max_displacement_m, drift.max_displacement_mm(), 1e-9);
    EXPECT_EQ((*verdict)->alarm, drift.alarm());
  }
  const std::map<std::string, std::string> after = AllRevisions(new_server);
  EXPECT_EQ(after.size(), before.size());
  for (const auto& [key, bytes] : before) EXPECT_EQ(after.count(key) ? after.at(key) : "", bytes) << key;

  // The old cell token authenticates on the new server, its outcome came along, a second import is refused.
  absl::StatusOr<v1::PlanPicksResponse> pick = Pick(new_server, token, PlantPickRequest(in, "cells/c1", false));
  ASSERT_TRUE(pick.ok()) << pick.status();
  client::Client cell = new_server.NewClient(token);
  v1::GetPickStatsRequest stats_request;
  stats_request.set_cell("cells/c1");
  v1::PickStats stats;
  ASSERT_TRUE(cell.picks().GetPickStats(cell.NewContext().get(), stats_request, &stats).ok());
  ASSERT_EQ(stats.grasp_points_size(), 1);
  EXPECT_EQ(stats.grasp_points(0).attempts(), 1);
  // Its report_id came along too: the same report retried against the new database is still one row.
  v1::ReportPickOutcomeResponse reported;
  ASSERT_TRUE(cell.picks().ReportPickOutcome(cell.NewContext().get(), SlippedReport(), &reported).ok());
  ASSERT_TRUE(cell.picks().GetPickStats(cell.NewContext().get(), stats_request, &stats).ok());
  EXPECT_EQ(stats.attempts(), 1);
  const CommandResult again = cli(new_server, "admin import --in " + file);
  EXPECT_EQ(again.exit_code, static_cast<int>(grpc::StatusCode::FAILED_PRECONDITION)) << again.out;
}

// ReplicasE2E's catalog check with the two replicas on one PostgreSQL database (how replicas on several machines
// share it): a gripper and a calibration changed through a are used by b's next PlanPicks.
TEST_F(PostgresE2E, AGripperAndACalibrationChangedThroughOneReplicaAreUsedByTheNextPickOnAnother) {
  BinpickdProcess a(uri_);
  ASSERT_TRUE(a.ok()) << a.log();
  BinpickdProcess b(uri_);
  ASSERT_TRUE(b.ok()) << b.log();
  const PlantInputs inputs = RenderPlantInputs();
  client::Client admin = a.NewClient();
  ASSERT_TRUE(CreatePlantCatalog(admin).ok());
  ASSERT_TRUE(CreatePlantCell(admin, inputs, "c1").ok());
  ASSERT_NO_FATAL_FAILURE(ExpectCatalogChangesThroughAAreUsedByB(a, b, inputs));
}

using HealthStatus = grpc::health::v1::HealthCheckResponse::ServingStatus;

// grpc.health.v1 Check for the empty service name (what balancers ask); UNKNOWN when the call itself fails.
HealthStatus CheckHealth(grpc::health::v1::Health::Stub& health) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(1));
  grpc::health::v1::HealthCheckResponse reply;
  if (!health.Check(&context, grpc::health::v1::HealthCheckRequest(), &reply).ok()) {
    return grpc::health::v1::HealthCheckResponse::UNKNOWN;
  }
  return reply.status();
}

// Polls Check every 50 ms until it says `want`; the time that took, or nullopt after `limit`.
std::optional<std::chrono::milliseconds> WaitForHealth(grpc::health::v1::Health::Stub& health, HealthStatus want,
                                                       std::chrono::seconds limit) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < limit) {
    if (CheckHealth(health) == want) {
      return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return std::nullopt;
}

// A call straight to the server over a plain channel: no service config, so no client-side health check hides
// the server's own answer and no retry repeats it.
template <typename Call>
grpc::Status Direct(const std::shared_ptr<grpc::Channel>& channel, const std::string& token, Call call) {
  grpc::ClientContext context;
  context.AddMetadata("authorization", "Bearer " + token);
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  return call(&context);
}

bool Alive(pid_t pid) {
  int status = 0;
  return waitpid(pid, &status, WNOHANG) == 0;
}

// h-ha's health probe, tested where the database can really go away: PostgreSQL stopped with -m immediate under a
// running binpickd (probe every 0.5 s) -> NOT_SERVING within 3 probe periods (+ slack for a loaded machine), a
// PlanPicks and a GetPart answer UNAVAILABLE (not INTERNAL), the process lives; PostgreSQL started again ->
// SERVING again and PlanPicks answers with grasps (the store made its connection again).
TEST_F(PostgresE2E, HealthIsNotServingAndCallsUnavailableWhileTheDatabaseIsDownAndServingAgainAfter) {
  absl::StatusOr<std::unique_ptr<PostgresServer>> pg = PostgresServer::Start();  // its own: this test stops it
  ASSERT_TRUE(pg.ok()) << pg.status();
  absl::StatusOr<std::string> uri = (*pg)->CreateDatabase();
  ASSERT_TRUE(uri.ok()) << uri.status();
  BinpickdProcess server(*uri, {"--health-probe-s", "0.5", "--log-level", "info"});
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin = server.NewClient();
  const PlantInputs inputs = RenderPlantInputs();
  ASSERT_TRUE(CreatePlantCatalog(admin).ok());
  absl::StatusOr<std::string> token = CreatePlantCell(admin, inputs, "c1");
  ASSERT_TRUE(token.ok()) << token.status();
  const std::shared_ptr<grpc::Channel> channel =
      grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto health = grpc::health::v1::Health::NewStub(channel);
  auto picks = v1::PickService::NewStub(channel);
  auto parts = v1::PartService::NewStub(channel);
  const v1::PlanPicksRequest request = PlantPickRequest(inputs, "cells/c1", false);
  v1::PlanPicksResponse reply;
  const auto pick = [&](grpc::ClientContext* c) { return picks->PlanPicks(c, request, &reply); };
  v1::GetPartRequest get;
  get.set_name("parts/l-joint");
  v1::Part part;
  const auto read = [&](grpc::ClientContext* c) { return parts->GetPart(c, get, &part); };
  ASSERT_EQ(CheckHealth(*health), grpc::health::v1::HealthCheckResponse::SERVING);
  ASSERT_TRUE(Direct(channel, *token, pick).ok());

  ASSERT_TRUE((*pg)->StopNow().ok());
  const auto down = WaitForHealth(*health, grpc::health::v1::HealthCheckResponse::NOT_SERVING,
                                  std::chrono::seconds(10));
  ASSERT_TRUE(down.has_value()) << "still SERVING 10 s after PostgreSQL stopped\n" << server.log();
  EXPECT_LE(down->count(), 1500 + 500) << "NOT_SERVING after " << down->count() << " ms (3 probe periods: 1500)";
  for (int i = 0; i < 3; ++i) {  // the first call after the loss and the ones after it
    const grpc::Status picked = Direct(channel, *token, pick);
    EXPECT_EQ(picked.error_code(), grpc::StatusCode::UNAVAILABLE) << picked.error_message();
    const grpc::Status got = Direct(channel, kAdminToken, read);
    EXPECT_EQ(got.error_code(), grpc::StatusCode::UNAVAILABLE) << got.error_message();
  }
  EXPECT_TRUE(Alive(server.pid())) << server.log();

  ASSERT_TRUE((*pg)->StartAgain().ok());
  const auto up = WaitForHealth(*health, grpc::health::v1::HealthCheckResponse::SERVING, std::chrono::seconds(15));
  ASSERT_TRUE(up.has_value()) << "not SERVING 15 s after PostgreSQL started again\n" << server.log();
  reply.Clear();
  const grpc::Status again = Direct(channel, *token, pick);
  ASSERT_TRUE(again.ok()) << again.error_message() << "\n" << server.log();
  EXPECT_GT(reply.grasps_size(), 0);
  EXPECT_TRUE(Direct(channel, kAdminToken, read).ok());
  std::printf("PostgreSQL down: NOT_SERVING after %lld ms; up again: SERVING after %lld ms\n",
              static_cast<long long>(down->count()), static_cast<long long>(up->count()));
}

}  // namespace
}  // namespace binpick::testing
