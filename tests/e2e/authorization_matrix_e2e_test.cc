// The authorization matrix, generated from what the server serves: the reflection service lists the services,
// the descriptor pool gives every method of every binpick service, and each method is called on a real binpickd
// with {no token, admin, own cell token, other cell token}. The codes are compared with the table below; a method
// the table does not know fails the test (so a new RPC cannot ship without its row).
// Requests are chosen so that no call destroys the fixture: writes name missing resources or carry invalid
// payloads, so an allowed caller gets NOT_FOUND / INVALID_ARGUMENT and a refused one PERMISSION_DENIED.

#include <map>
#include <set>
#include <string>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/text_format.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "binpick/v1/cells.grpc.pb.h"
#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;
namespace pb = google::protobuf;
using grpc::StatusCode;
constexpr StatusCode OK = StatusCode::OK, UNAUTH = StatusCode::UNAUTHENTICATED,
                     DENIED = StatusCode::PERMISSION_DENIED, NOT_FOUND = StatusCode::NOT_FOUND,
                     INVALID = StatusCode::INVALID_ARGUMENT, PRECONDITION = StatusCode::FAILED_PRECONDITION;

// One method's row: the request (text format) and the codes for {no token, admin, own cell, other cell}.
struct Row {
  const char* request;
  StatusCode none, admin, own, other;
};

// The fixture: part p1, gripper g1, cells "own" and "other" (each with its token), no calibrations.
const std::map<std::string, Row>& ExpectedMatrix() {
  static const auto* rows = new std::map<std::string, Row>{
      {"binpick.v1.PartService.GetPart", {R"(name: "parts/p1")", UNAUTH, OK, OK, OK}},
      {"binpick.v1.PartService.ListParts", {"", UNAUTH, OK, OK, OK}},
      {"binpick.v1.PartService.CreatePart", {R"(part_id: "p2")", UNAUTH, INVALID, DENIED, DENIED}},
      {"binpick.v1.PartService.UpdatePart", {R"(part { name: "parts/nope" })", UNAUTH, NOT_FOUND, DENIED, DENIED}},
      {"binpick.v1.PartService.DeletePart", {R"(name: "parts/nope")", UNAUTH, NOT_FOUND, DENIED, DENIED}},
      {"binpick.v1.GripperService.GetGripper", {R"(name: "grippers/g1")", UNAUTH, OK, OK, OK}},
      {"binpick.v1.GripperService.ListGrippers", {"", UNAUTH, OK, OK, OK}},
      {"binpick.v1.GripperService.CreateGripper", {R"(gripper_id: "g2")", UNAUTH, INVALID, DENIED, DENIED}},
      {"binpick.v1.GripperService.UpdateGripper",
       {R"(gripper { name: "grippers/nope" })", UNAUTH, NOT_FOUND, DENIED, DENIED}},
      {"binpick.v1.GripperService.DeleteGripper", {R"(name: "grippers/nope")", UNAUTH, NOT_FOUND, DENIED, DENIED}},
      {"binpick.v1.CellService.GetCell", {R"(name: "cells/own")", UNAUTH, OK, OK, DENIED}},
      {"binpick.v1.CellService.ListCells", {"", UNAUTH, OK, OK, OK}},  // a cell lists itself only (below)
      {"binpick.v1.CellService.CreateCell", {R"(cell_id: "Bad Id")", UNAUTH, INVALID, DENIED, DENIED}},
      {"binpick.v1.CellService.UpdateCell",
       {R"(cell { name: "cells/own" default_part: "parts/nope" })", UNAUTH, NOT_FOUND, NOT_FOUND, DENIED}},
      {"binpick.v1.CellService.DeleteCell", {R"(name: "cells/nope")", UNAUTH, NOT_FOUND, DENIED, DENIED}},
      {"binpick.v1.CalibrationService.GetCalibration",
       {R"(name: "cells/own/calibrations/nope")", UNAUTH, NOT_FOUND, NOT_FOUND, DENIED}},
      {"binpick.v1.CalibrationService.ListCalibrations", {R"(parent: "cells/own")", UNAUTH, OK, OK, DENIED}},
      {"binpick.v1.CalibrationService.CreateCalibration",
       {R"(parent: "cells/own" calibration_id: "Bad Id")", UNAUTH, INVALID, INVALID, DENIED}},
      {"binpick.v1.CalibrationService.UpdateCalibration",
       {R"(calibration { name: "cells/own/calibrations/nope" })", UNAUTH, NOT_FOUND, NOT_FOUND, DENIED}},
      {"binpick.v1.CalibrationService.DeleteCalibration",
       {R"(name: "cells/own/calibrations/nope")", UNAUTH, NOT_FOUND, NOT_FOUND, DENIED}},
      {"binpick.v1.CalibrationService.SolveHomography", {R"(parent: "cells/own")", UNAUTH, INVALID, INVALID, DENIED}},
      {"binpick.v1.CalibrationService.SolveSensorToWorld",
       {R"(parent: "cells/own")", UNAUTH, INVALID, INVALID, DENIED}},
      {"binpick.v1.CalibrationService.VerifySensorToWorld",
       {R"(measurement { parent: "cells/own" })", UNAUTH, PRECONDITION, PRECONDITION, DENIED}},
      {"binpick.v1.CalibrationService.SolvePerArea", {R"(parent: "cells/own")", UNAUTH, INVALID, INVALID, DENIED}},
      {"binpick.v1.CalibrationService.SolveHandEye", {R"(parent: "cells/own")", UNAUTH, INVALID, INVALID, DENIED}},
      {"binpick.v1.PickService.PlanPicks",
       {R"(cell: "cells/own" image { data: "x" })", UNAUTH, INVALID, INVALID, DENIED}},
      {"binpick.v1.PickService.ReportPickOutcome", {R"(cell: "cells/own")", UNAUTH, INVALID, INVALID, DENIED}},
      {"binpick.v1.PickService.GetPickStats", {R"(cell: "cells/own")", UNAUTH, OK, OK, DENIED}},
      // Server streaming; the test database is one chunk, so a unary call sees the whole reply.
      {"binpick.v1.AdminService.BackupDatabase", {"", UNAUTH, OK, DENIED, DENIED}},
      {"binpick.v1.AdminService.ExportCatalog", {"", UNAUTH, OK, DENIED, DENIED}},
      // Client streaming; one chunk that is not a catalog.
      {"binpick.v1.AdminService.ImportCatalog", {R"(data: "x")", UNAUTH, INVALID, DENIED, DENIED}},
  };
  return *rows;
}

// The services the server lists through reflection (what grpcurl sees), binpick ones only.
std::vector<std::string> ServedBinpickServices(const std::shared_ptr<grpc::Channel>& channel) {
  auto stub = grpc::reflection::v1alpha::ServerReflection::NewStub(channel);
  grpc::ClientContext context;
  auto stream = stub->ServerReflectionInfo(&context);
  grpc::reflection::v1alpha::ServerReflectionRequest request;
  request.set_list_services("");
  stream->Write(request);
  stream->WritesDone();
  grpc::reflection::v1alpha::ServerReflectionResponse response;
  std::vector<std::string> out;
  while (stream->Read(&response)) {
    for (const auto& service : response.list_services_response().service()) {
      if (service.name().rfind("binpick.", 0) == 0) out.push_back(service.name());
    }
  }
  EXPECT_TRUE(stream->Finish().ok());
  return out;
}

StatusCode CallGeneric(grpc::GenericStub* stub, const pb::MethodDescriptor& method, const std::string& request_text,
                       const std::string& token) {
  std::unique_ptr<pb::Message> request(
      pb::MessageFactory::generated_factory()->GetPrototype(method.input_type())->New());
  EXPECT_TRUE(pb::TextFormat::ParseFromString(request_text, request.get())) << method.full_name();
  const std::string bytes = request->SerializeAsString();
  grpc::Slice slice(bytes);
  grpc::ByteBuffer request_buffer(&slice, 1), response_buffer;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  grpc::CompletionQueue cq;
  const std::string path = "/" + method.service()->full_name() + "/" + method.name();
  auto call = stub->PrepareUnaryCall(&context, path, request_buffer, &cq);
  call->StartCall();
  grpc::Status status;
  call->Finish(&response_buffer, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  return status.error_code();
}

std::string CodeName(StatusCode code) {
  switch (code) {
    case OK: return "OK";
    case UNAUTH: return "UNAUTH";
    case DENIED: return "DENIED";
    case NOT_FOUND: return "NOT_FOUND";
    case INVALID: return "INVALID";
    case PRECONDITION: return "PRECONDITION";
    default: return "code " + std::to_string(static_cast<int>(code));
  }
}

TEST(AuthorizationMatrixE2E, EveryMethodOfEveryServiceAnswersAsTheTableSays) {
  TempDir dir;
  BinpickdProcess server(dir.file("m.db"));
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin = server.NewClient();
  v1::CreatePartRequest cp;
  cp.set_part_id("p1");
  *cp.mutable_part() = DemoPart();
  v1::Part part;
  ASSERT_TRUE(admin.parts().CreatePart(admin.NewContext().get(), cp, &part).ok());
  v1::CreateGripperRequest cg;
  cg.set_gripper_id("g1");
  *cg.mutable_gripper() = DemoGripper();
  v1::Gripper gripper;
  ASSERT_TRUE(admin.grippers().CreateGripper(admin.NewContext().get(), cg, &gripper).ok());
  std::map<std::string, std::string> tokens;
  for (const char* id : {"own", "other"}) {
    v1::CreateCellRequest cc;
    cc.set_cell_id(id);
    v1::Cell cell;
    ASSERT_TRUE(admin.cells().CreateCell(admin.NewContext().get(), cc, &cell).ok());
    tokens[id] = cell.token();
  }
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  grpc::GenericStub stub(channel);
  const std::vector<std::string> services = ServedBinpickServices(channel);
  EXPECT_GE(services.size(), 5u);
  std::set<std::string> seen;
  std::string actual_table;
  for (const std::string& service_name : services) {
    const pb::ServiceDescriptor* service = pb::DescriptorPool::generated_pool()->FindServiceByName(service_name);
    ASSERT_NE(service, nullptr) << service_name << " is served but not in the test's descriptor pool";
    for (int m = 0; m < service->method_count(); ++m) {
      const pb::MethodDescriptor& method = *service->method(m);
      seen.insert(method.full_name());
      const auto row = ExpectedMatrix().find(method.full_name());
      if (row == ExpectedMatrix().end()) {
        ADD_FAILURE() << method.full_name() << " has no row in the authorization matrix: add one";
        continue;
      }
      const Row& r = row->second;
      const StatusCode got[4] = {CallGeneric(&stub, method, r.request, ""),
                                 CallGeneric(&stub, method, r.request, kAdminToken),
                                 CallGeneric(&stub, method, r.request, tokens["own"]),
                                 CallGeneric(&stub, method, r.request, tokens["other"])};
      const StatusCode want[4] = {r.none, r.admin, r.own, r.other};
      actual_table += method.full_name() + ": " + CodeName(got[0]) + ", " + CodeName(got[1]) + ", " +
                      CodeName(got[2]) + ", " + CodeName(got[3]) + "\n";
      const char* who[4] = {"no token", "admin", "own cell", "other cell"};
      for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(CodeName(got[i]), CodeName(want[i])) << method.full_name() << " called by " << who[i];
      }
    }
  }
  for (const auto& [name, row] : ExpectedMatrix()) {
    EXPECT_TRUE(seen.count(name)) << name << " is in the table but the server does not serve it";
  }
  std::printf("%s", actual_table.c_str());
  // ListCells is open to cell tokens but shows a cell only itself.
  client::Client own = server.NewClient(tokens["own"]);
  v1::ListCellsResponse cells;
  ASSERT_TRUE(own.cells().ListCells(own.NewContext().get(), v1::ListCellsRequest(), &cells).ok());
  ASSERT_EQ(cells.cells_size(), 1);
  EXPECT_EQ(cells.cells(0).name(), "cells/own");
}

}  // namespace
}  // namespace binpick::testing
