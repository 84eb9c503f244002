// binpickd on PostgreSQL end to end (issue #18): the demo 2D and 3D picks answer exactly as on SQLite, and a
// SQLite catalog moved with `binpick admin export/import` compares equal revision by revision, its cell tokens
// still valid. The PostgreSQL server is started by the test (tests/server/postgres_fixture.h).

#include <google/protobuf/util/message_differencer.h>

#include <gtest/gtest.h>

#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/plant_fixture.h"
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
  v1::ReportPickOutcomeRequest report;
  report.set_cell("cells/c1");
  report.set_part("parts/l-joint");
  report.set_grasp_point("arm_x_end");
  report.set_success(false);
  report.set_reason("slipped");
  for (double v : {0.1, 0.2, 0.3}) report.mutable_x_wt()->add_position_m(v);
  for (double v : {1.0, 0.0, 0.0, 0.0}) report.mutable_x_wt()->add_quaternion_wxyz(v);
  v1::ReportPickOutcomeResponse reported;
  const grpc::Status s = cell.picks().ReportPickOutcome(cell.NewContext().get(), report, &reported);
  ASSERT_TRUE(s.ok()) << s.error_message();
}

TEST_F(PostgresE2E, ASqliteCatalogExportedAndImportedIntoPostgresComparesEqualAndItsTokensStillWork) {
  const PlantInputs in = RenderPlantInputs();
  std::string token;
  std::map<std::string, std::string> before;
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
  const CommandResult again = cli(new_server, "admin import --in " + file);
  EXPECT_EQ(again.exit_code, static_cast<int>(grpc::StatusCode::FAILED_PRECONDITION)) << again.out;
}

}  // namespace
}  // namespace binpick::testing
