// binpickd as a process: persistence across restarts, kill -9, schema versions, reflection and health.

#include <sqlite3.h>

#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

void ExecSql(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

TEST(ServerLifecycleE2E, ResourcesSurviveARestart) {
  TempDir dir;
  {
    BinpickdProcess server(dir.file("db.sqlite"));
    ASSERT_TRUE(server.ok()) << server.log();
    client::Client c = server.NewClient();
    v1::CreatePartRequest req;
    req.set_part_id("kept");
    *req.mutable_part() = DemoPart();
    v1::Part part;
    ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), req, &part).ok());
  }
  BinpickdProcess again(dir.file("db.sqlite"));
  ASSERT_TRUE(again.ok()) << again.log();
  client::Client c = again.NewClient();
  v1::GetPartRequest get;
  get.set_name("parts/kept");
  v1::Part part;
  ASSERT_TRUE(c.parts().GetPart(c.NewContext().get(), get, &part).ok());
  EXPECT_EQ(part.grasp_points_size(), 12);
  EXPECT_FALSE(part.mesh().data().empty());
}

TEST(ServerLifecycleE2E, CalibrationWriteSurvivesKillMinus9RightAfterTheReply) {
  TempDir dir;
  std::string token;
  {
    BinpickdProcess server(dir.file("db.sqlite"));
    ASSERT_TRUE(server.ok()) << server.log();
    client::Client c = server.NewClient();
    v1::CreateCellRequest cc;
    cc.set_cell_id("c");
    v1::Cell cell;
    ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
    v1::CreateCalibrationRequest req;
    req.set_parent("cells/c");
    req.set_calibration_id("k");
    req.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
    req.mutable_calibration()->set_active(true);
    for (double p : {0.5, 0.0, 1.2}) req.mutable_calibration()->mutable_x_ws()->add_position_m(p);
    for (double q : {0.0, 1.0, 0.0, 0.0}) req.mutable_calibration()->mutable_x_ws()->add_quaternion_wxyz(q);
    v1::Calibration out;
    ASSERT_TRUE(c.calibrations().CreateCalibration(c.NewContext().get(), req, &out).ok());
    server.Stop(/*hard=*/true);
  }
  BinpickdProcess again(dir.file("db.sqlite"));
  ASSERT_TRUE(again.ok()) << again.log();
  client::Client c = again.NewClient();
  v1::GetCalibrationRequest get;
  get.set_name("cells/c/calibrations/k");
  v1::Calibration calibration;
  ASSERT_TRUE(c.calibrations().GetCalibration(c.NewContext().get(), get, &calibration).ok());
  EXPECT_TRUE(calibration.active());
  EXPECT_DOUBLE_EQ(calibration.x_ws().position_m(2), 1.2);
}

TEST(ServerLifecycleE2E, RefusesADatabaseNewerThanTheBinary) {
  TempDir dir;
  { BinpickdProcess first(dir.file("db.sqlite")); ASSERT_TRUE(first.ok()); }
  ExecSql(dir.file("db.sqlite"), "INSERT INTO schema_migrations VALUES (999, '0999_future', 0)");
  BinpickdProcess refused(dir.file("db.sqlite"));
  EXPECT_FALSE(refused.ok());
  EXPECT_EQ(refused.exit_code(), 2);
  EXPECT_NE(refused.log().find("schema version 999"), std::string::npos) << refused.log();
  EXPECT_NE(refused.log().find("newer binpickd"), std::string::npos) << refused.log();
}

TEST(ServerLifecycleE2E, RefusesAFileThatIsNotADatabase) {
  TempDir dir;
  { std::ofstream(dir.file("junk.db")) << "this is not sqlite, just text that is long enough to be read as a header"; }
  BinpickdProcess refused(dir.file("junk.db"));
  EXPECT_FALSE(refused.ok());
  EXPECT_EQ(refused.exit_code(), 2) << refused.log();
}

TEST(ServerLifecycleE2E, ReflectionListsTheServicesAndHealthIsServingWithoutToken) {
  TempDir dir;
  BinpickdProcess server(dir.file("db.sqlite"));
  ASSERT_TRUE(server.ok()) << server.log();
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());

  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext hc;
  grpc::health::v1::HealthCheckResponse hr;
  ASSERT_TRUE(health->Check(&hc, {}, &hr).ok());
  EXPECT_EQ(hr.status(), grpc::health::v1::HealthCheckResponse::SERVING);

  auto reflection = grpc::reflection::v1alpha::ServerReflection::NewStub(channel);
  grpc::ClientContext rc;
  auto stream = reflection->ServerReflectionInfo(&rc);
  grpc::reflection::v1alpha::ServerReflectionRequest req;
  req.set_list_services("");
  ASSERT_TRUE(stream->Write(req));
  grpc::reflection::v1alpha::ServerReflectionResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  std::set<std::string> services;
  for (const auto& s : resp.list_services_response().service()) services.insert(s.name());
  for (const char* expected : {"binpick.v1.PartService", "binpick.v1.GripperService", "binpick.v1.CellService",
                               "binpick.v1.CalibrationService", "grpc.health.v1.Health"}) {
    EXPECT_TRUE(services.count(expected)) << expected;
  }
  // grpcurl describes a service before it calls it: it asks for the file that holds the symbol. Health too, as
  // README's `grpcurl -plaintext ADDR grpc.health.v1.Health/Check` does (it failed: "Symbol not found").
  for (const char* symbol : {"binpick.v1.PartService", "grpc.health.v1.Health"}) {
    req.set_file_containing_symbol(symbol);
    ASSERT_TRUE(stream->Write(req));
    ASSERT_TRUE(stream->Read(&resp));
    EXPECT_FALSE(resp.has_error_response()) << symbol << ": " << resp.error_response().error_message();
    EXPECT_GT(resp.file_descriptor_response().file_descriptor_proto_size(), 0) << symbol;
  }
  stream->WritesDone();
}

}  // namespace
}  // namespace binpick::testing

namespace binpick::testing {
namespace {

TEST(ServerLifecycleE2E, ServesTlsWithCertAndKeyAndRefusesPlaintextClients) {
  TempDir dir;
  const std::string cert = dir.file("cert.pem"), key = dir.file("key.pem");
  const std::string openssl = "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost "
                              "-addext subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " + key + " -out " + cert +
                              " > /dev/null 2>&1";
  if (std::system(openssl.c_str()) != 0) GTEST_SKIP() << "openssl command not available";
  BinpickdProcess server(dir.file("db.sqlite"), {"--tls-cert", cert, "--tls-key", key});
  ASSERT_TRUE(server.ok()) << server.log();
  client::ClientOptions options;
  options.address = "localhost:" + std::to_string(server.port());
  options.token = kAdminToken;
  options.tls = true;
  options.ca_cert_pem = *client::ReadFileBytes(cert);
  options.timeout = std::chrono::seconds(10);
  client::Client tls(options);
  v1::ListPartsResponse parts;
  const grpc::Status ok = tls.parts().ListParts(tls.NewContext().get(), {}, &parts);
  EXPECT_TRUE(ok.ok()) << ok.error_message();
  options.tls = false;
  options.timeout = std::chrono::seconds(2);
  client::Client plain(options);
  EXPECT_FALSE(plain.parts().ListParts(plain.NewContext().get(), {}, &parts).ok());
}

}  // namespace
}  // namespace binpick::testing
